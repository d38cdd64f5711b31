//! The learner's whole state, for a checkpoint: counters, the target
//! noise's stream, and every network's, target's and Adam moment's tensors.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};
use tch::Tensor;

use super::Learner;
use crate::learn::error::TrainError;
use crate::learn::rng_state::RngState;

/// A learner's counters and random stream, as a checkpoint keeps them
/// beside its tensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnerState {
    /// Gradient updates made.
    pub updates: u64,
    /// Each Adam's step count: actor, critic (and TD3's second critic).
    pub adam_steps: Vec<i64>,
    /// The target noise's stream.
    pub rng: RngState,
}

impl Learner {
    /// The whole state a checkpoint needs: the counters and the target
    /// noise's stream, and every network's, target's and Adam moment's
    /// tensors by name.
    pub fn state(&self) -> (LearnerState, Vec<(String, Tensor)>) {
        let mut tensors = Vec::new();
        let mut stores = vec![
            ("actor", &self.actor_vs),
            ("actor_t", &self.actor_t_vs),
            ("critic", &self.critic_vs),
            ("critic_t", &self.critic_t_vs),
        ];
        if let Some(t) = &self.twin {
            stores.push(("twin", &t.vs));
            stores.push(("twin_t", &t.t_vs));
        }
        for (prefix, vs) in stores {
            for (name, t) in vs.variables() {
                tensors.push((format!("{prefix}.{name}"), t));
            }
        }
        let mut steps = Vec::new();
        let mut opts = vec![
            ("opt.actor", &self.actor_opt),
            ("opt.critic", &self.critic_opt),
        ];
        if let Some(t) = &self.twin {
            opts.push(("opt.twin", &t.opt));
        }
        for (prefix, opt) in opts {
            let (step, moments) = opt.state(prefix);
            steps.push(step);
            tensors.extend(moments);
        }
        let state = LearnerState {
            updates: self.updates,
            adam_steps: steps,
            rng: RngState::of(&self.rng),
        };
        (state, tensors)
    }

    /// Restores what [`Learner::state`] gave, into a learner built with
    /// the same configuration; the error names what does not fit.
    pub fn restore(
        &mut self,
        state: &LearnerState,
        saved: &HashMap<String, Tensor>,
    ) -> Result<(), TrainError> {
        let bad = |m: String| TrainError::Checkpoint(m);
        let mut stores = vec![
            ("actor", &mut self.actor_vs),
            ("actor_t", &mut self.actor_t_vs),
            ("critic", &mut self.critic_vs),
            ("critic_t", &mut self.critic_t_vs),
        ];
        if let Some(t) = &mut self.twin {
            stores.push(("twin", &mut t.vs));
            stores.push(("twin_t", &mut t.t_vs));
        }
        for (prefix, vs) in stores {
            for (name, mut t) in vs.variables() {
                let key = format!("{prefix}.{name}");
                let src = saved
                    .get(&key)
                    .ok_or_else(|| bad(format!("no tensor {key}")))?;
                if src.size() != t.size() {
                    return Err(bad(format!(
                        "{key}: shape {:?}, the configuration makes {:?}",
                        src.size(),
                        t.size()
                    )));
                }
                tch::no_grad(|| t.copy_(src));
            }
        }
        let mut opts = vec![
            ("opt.actor", &mut self.actor_opt),
            ("opt.critic", &mut self.critic_opt),
        ];
        if let Some(t) = &mut self.twin {
            opts.push(("opt.twin", &mut t.opt));
        }
        if opts.len() != state.adam_steps.len() {
            return Err(bad(format!(
                "{} optimisers saved, the configuration has {}",
                state.adam_steps.len(),
                opts.len()
            )));
        }
        for ((prefix, opt), &step) in opts.into_iter().zip(&state.adam_steps) {
            opt.restore(prefix, step, saved)?;
        }
        self.rng = state
            .rng
            .try_rng()
            .ok_or_else(|| bad("the learner's random stream is malformed".into()))?;
        self.updates = state.updates;
        Ok(())
    }
}
