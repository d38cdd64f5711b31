//! `tune`'s optional RL stage before the search: the trainer over the
//! training days (feature `train`), its settings and what it did.

use super::*;

/// What the RL stage did, for the sidecar and the printout.
#[cfg_attr(not(feature = "train"), allow(dead_code))]
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RlSummary {
    pub(super) episodes: u64,
    pub(super) updates: u64,
    pub(super) wall_s: f64,
    /// The mean ratio to the base over the training days of the stage's
    /// trained actor.
    pub(super) ratio: f64,
    /// Whether it beats the start there (the search then starts from it).
    pub(super) improved: bool,
}

/// The RL stage's hyper-parameters: `TrainConfig::family_stage` with
/// `--rl-set` over them.
pub(super) fn rl_config(a: &Args) -> Result<crate::learn::TrainConfig> {
    crate::learn::TrainConfig::family_stage(a.seed, a.rl_episodes, &a.hidden)
        .with_overrides(&a.rl_set)
        .map_err(|e| anyhow!("--rl-set: {}", e.message))
}

/// The RL stage's hyper-parameters as a TOML table, for the sidecar.
pub(super) fn rl_table(a: &Args) -> Result<toml::Table> {
    toml::Table::try_from(rl_config(a)?).map_err(|e| anyhow!("--rl-set: {e}"))
}

/// The RL stage: the trainer over the training days from `start`; gives
/// the actor the search starts from (the stage's trained actor if it beats
/// the start on the training days, else the start), what the stage did and
/// its trained actor (the best of its tested actors and its last one, on
/// the training days). It writes the stage's episode log.
#[cfg(feature = "train")]
pub(super) fn rl_stage(
    a: &Args,
    scenario: &crate::scenario::Scenario,
    meta: &PolicyMeta,
    days: &Days,
    start: &crate::policy::ActorWeights,
    files: &Artifacts,
) -> Result<(
    crate::policy::ActorWeights,
    Option<(RlSummary, crate::policy::ActorWeights)>,
)> {
    use crate::learn::{export, host};
    if a.rl_episodes == 0 {
        return Ok((start.clone(), None));
    }
    let cfg = rl_config(a)?;
    let log_path = files.training_log();
    if let Some(dir) = log_path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    }
    let mut log = std::io::BufWriter::new(
        std::fs::File::create(&log_path)
            .with_context(|| format!("{}: cannot create", log_path.display()))?,
    );
    writeln!(log, "{}", export::LOG_HEADER)?;
    let bar = crate::cli::progress::bar(a.rl_episodes, &format!("tune {} (RL)", files.name()));
    let stop = AtomicBool::new(false);
    let mut io_error = None;
    let family = host::FamilyRun {
        days: std::sync::Arc::clone(&days.train),
        meta: meta.clone(),
    };
    let stage = host::stage(&scenario.config, &cfg, family, start, &stop, &mut |e| {
        bar.set_position(e.episode);
        if let Err(err) = writeln!(log, "{}", export::log_row(e)).and_then(|()| log.flush()) {
            io_error.get_or_insert(err);
        }
    })?;
    bar.finish_and_clear();
    if let Some(e) = io_error {
        return Err(anyhow!("{}: {e}", log_path.display()));
    }
    let summary = RlSummary {
        episodes: stage.run.log.len() as u64,
        updates: stage.run.updates,
        wall_s: stage.run.wall_s,
        ratio: stage.ratio,
        improved: stage.ratio > stage.start_ratio,
    };
    Ok((stage.from(start).clone(), Some((summary, stage.trained))))
}

/// Without the trainer there is no RL stage.
#[cfg(not(feature = "train"))]
pub(super) fn rl_stage(
    a: &Args,
    _scenario: &crate::scenario::Scenario,
    _meta: &PolicyMeta,
    _days: &Days,
    start: &crate::policy::ActorWeights,
    _files: &Artifacts,
) -> Result<(
    crate::policy::ActorWeights,
    Option<(RlSummary, crate::policy::ActorWeights)>,
)> {
    if a.rl_episodes == 0 {
        Ok((start.clone(), None))
    } else {
        Err(anyhow!(
            "--rl-episodes needs the trainer: build with --features train (bringup/setup.sh --torch)"
        ))
    }
}
