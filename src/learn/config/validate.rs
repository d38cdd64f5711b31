//! The checks of a [`TrainConfig`]'s ranges, each error naming its field.

use super::{ConfigError, TrainConfig};

impl TrainConfig {
    /// Checks ranges; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check_learning()?;
        self.check_demonstrations()?;
        self.check_updates()?;
        self.check_search()
    }

    /// The learner's rates, discount, noise and batches.
    fn check_learning(&self) -> Result<(), ConfigError> {
        positive("actor_lr", self.actor_lr)?;
        positive("critic_lr", self.critic_lr)?;
        positive("tau", self.tau)?;
        positive("max_minutes", self.max_minutes)?;
        positive("updates_per_step", self.updates_per_step)?;
        positive("bc_lr", self.bc_lr)?;
        for (name, v) in [("l2", self.l2), ("bc_l2", self.bc_l2)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::field(name, format!("must be >= 0 (got {v})")));
            }
        }
        if !(0.0..=1.0).contains(&self.gamma) || !(0.0..=1.0).contains(&self.noise_decay) {
            return Err(ConfigError::rule(
                "gamma",
                "train.gamma and train.noise_decay must be in [0, 1]",
            ));
        }
        if !(self.noise_variance >= 0.0 && self.noise_min_variance >= 0.0) {
            return Err(ConfigError::rule(
                "noise_variance",
                "train.noise_variance and train.noise_min_variance must be >= 0",
            ));
        }
        if self.batch == 0
            || self.buffer < self.batch
            || self.hidden.is_empty()
            || self.hidden.contains(&0)
        {
            return Err(ConfigError::rule(
                "batch",
                "train.batch, train.buffer (>= batch) and train.hidden must be positive",
            ));
        }
        Ok(())
    }

    /// The warm start's demonstrations and behaviour cloning.
    fn check_demonstrations(&self) -> Result<(), ConfigError> {
        if !(self.bc_weight.is_finite() && self.bc_weight >= 0.0) || self.bc_batch == 0 {
            return Err(ConfigError::rule(
                "bc_weight",
                "train.bc_weight must be >= 0 and train.bc_batch >= 1",
            ));
        }
        if !(self.demo_noise.is_finite() && self.demo_noise >= 0.0) {
            return Err(ConfigError::field(
                "demo_noise",
                format!("must be >= 0 (got {})", self.demo_noise),
            ));
        }
        if self.demo_episodes > 0 && self.teachers.is_empty() {
            return Err(ConfigError::field(
                "teachers",
                "needs at least one teacher when demo_episodes > 0",
            ));
        }
        Ok(())
    }

    /// Evaluation, the action penalty, BC's decay and TD3's settings.
    fn check_updates(&self) -> Result<(), ConfigError> {
        if self.eval_every == 0 {
            return Err(ConfigError::rule(
                "eval_every",
                "train.eval_every must be >= 1",
            ));
        }
        if !(self.action_l2.is_finite() && self.action_l2 >= 0.0) {
            return Err(ConfigError::field(
                "action_l2",
                format!("must be a finite number >= 0 (got {})", self.action_l2),
            ));
        }
        if !(self.bc_decay > 0.0 && self.bc_decay <= 1.0) {
            return Err(ConfigError::field(
                "bc_decay",
                format!("must be in (0, 1] (got {})", self.bc_decay),
            ));
        }
        if self.policy_delay == 0 || self.n_step == 0 || self.n_step > 100 {
            return Err(ConfigError::rule(
                "policy_delay",
                "train.policy_delay must be >= 1 and train.n_step in 1..=100",
            ));
        }
        for (name, v) in [
            ("target_noise", self.target_noise),
            ("target_noise_clip", self.target_noise_clip),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::field(name, format!("must be >= 0 (got {v})")));
            }
        }
        Ok(())
    }

    /// The direct search after training.
    fn check_search(&self) -> Result<(), ConfigError> {
        if !(self.search_max_minutes.is_finite() && self.search_max_minutes >= 0.0) {
            return Err(ConfigError::field(
                "search_max_minutes",
                format!("must be >= 0 (got {})", self.search_max_minutes),
            ));
        }
        if self.search_generations > 0 {
            positive("search_sigma", self.search_sigma)?;
            positive("search_step", self.search_step)?;
            if self.search_directions == 0
                || self.search_top == 0
                || self.search_top > self.search_directions
            {
                return Err(ConfigError::rule(
                    "search_directions",
                    "train.search_directions must be >= 1 and train.search_top in 1..=search_directions",
                ));
            }
        }
        const MAX_SEARCH: u64 = 10_000_000;
        if self
            .search_generations
            .saturating_mul(self.search_directions as u64)
            > MAX_SEARCH
        {
            return Err(ConfigError::field(
                "search_generations × search_directions",
                format!("at most {MAX_SEARCH} episode pairs"),
            ));
        }
        Ok(())
    }
}

/// `Ok` when `v` is a finite number above zero; the error names `name`.
fn positive(name: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::field(name, format!("must be > 0 (got {v})")))
    }
}
