//! `uavreg tune --scenario FILE --out policies/NAME [--days K] [--seed S] …`:
//! a residual policy on the observed planner, trained over K training days
//! of the scenario's family ([`crate::learn::family`]): optionally an RL
//! stage (`--rl-episodes`: TD3 or DDPG in the APC structure, feature
//! `train`), then the direct search, then the check on the validation
//! days. Writes NAME.toml, NAME.safetensors, NAME.search.csv and, after an
//! RL stage, NAME.log.csv and the stage's trained actor as the policy
//! NAME-rl.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, anyhow};

use crate::control::optimum::{SearchConfig, static_optimum};
use crate::control::passive::Passive;
use crate::control::trained::PolicyController;
use crate::env::{ActionDecoding, EdgeRule, Env, Residual, Status};
use crate::episode::run_episode;
use crate::learn::family::{
    Days, FamilyOutcome, FamilySettings, initial_weights, policy_from, residual_normalization,
    train,
};
use crate::learn::search::SearchSettings;
use crate::measure::{episode_score, settled_level, transition_gain};
use crate::model::AccessModel;
use crate::policy::file::{
    ActionMeta, ActorMeta, EvalMeta, FORMAT, ScenarioRef, TrainingMeta, sha256_hex,
};
use crate::policy::{ActorWeights, Artifacts, Policy, PolicyMeta};

mod rl;
mod sidecar;

use rl::{RlSummary, rl_config, rl_stage, rl_table};
use sidecar::{algorithm, evaluate, sidecar};

/// Options of `tune`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scenario file (TOML): the family's file.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Output path without extension, e.g. `policies/quit-n5`.
    #[arg(long)]
    pub out: PathBuf,
    /// Training days of the family.
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub days: u64,
    /// First training day's draw seed (days FIRST .. FIRST + DAYS − 1, all
    /// below the held-out seeds).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub first_day: u64,
    /// Validation days, drawn after the training days: the search's result
    /// is kept only if it also beats the untrained policy (its base) there.
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u64).range(0..=10_000))]
    pub validation_days: u64,
    /// Least gain of the mean ratio to the base over the validation days
    /// for the search's result to be kept (0.001: 0.1%); a smaller gain is
    /// within what one correction does by chance to a day it never saw.
    #[arg(long, default_value_t = 0.001)]
    pub min_gain: f64,
    /// Seed of the initial weights and of the search's directions.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The base planner's lead, epochs.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=10))]
    pub lead: u32,
    /// Longest correction, as a fraction of d_max.
    #[arg(long, default_value_t = 0.5)]
    pub scale: f64,
    /// Hidden widths of the actor, comma-separated.
    #[arg(long, default_value = "64,64", value_delimiter = ',')]
    pub hidden: Vec<usize>,
    /// Search generations.
    #[arg(long, default_value_t = 300)]
    pub generations: u64,
    /// Mirrored direction pairs per generation.
    #[arg(long, default_value_t = 8)]
    pub directions: usize,
    /// Perturbation σ per weight.
    #[arg(long, default_value_t = 0.02)]
    pub sigma: f64,
    /// Wall-clock budget of the search, minutes (0: none; a budget makes
    /// the outcome depend on the machine's speed).
    #[arg(long, default_value_t = 0.0)]
    pub max_minutes: f64,
    /// Search threads (0: one per core). The outcome does not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Episodes of the RL stage before the search: the trainer's TD3 (or
    /// DDPG) in the APC structure over the training days, starting from
    /// the untrained policy, which is its base (0: no RL stage). Needs a
    /// build with feature `train`.
    #[arg(long, default_value_t = 0)]
    pub rl_episodes: u64,
    /// A hyper-parameter of the RL stage, `name=value`, over the stage's
    /// defaults (docs/training.md, "The RL stage over a family"); repeatable.
    #[arg(long = "rl-set", value_name = "NAME=VALUE")]
    pub rl_set: Vec<String>,
}

/// Trains, writes the policy and prints where it went.
pub fn run(a: Args) -> Result<()> {
    let began = std::time::Instant::now();
    check(&a)?;
    let scenario = super::load(&a.scenario)?;
    let files = Artifacts::at(&a.out)
        .ok_or_else(|| anyhow!("--out {}: needs a file name", a.out.display()))?;
    let name = files.name().to_string();
    let (residual, settings) = family_settings(&a, &scenario);
    let mut meta = sidecar(&a, &scenario, &name, residual)?;
    let n = scenario.config.uavs.len();
    let start = initial_weights(meta.state_dim(), &a.hidden, 2 * n, a.seed);
    let days = Days::draw(&scenario, &settings)?;
    let (from, stage) = rl_stage(&a, &scenario, &meta, &days, &start, &files)?;
    let rl = stage.as_ref().map(|(r, _)| *r);
    let run = search(&a, &days, &meta, &start, &from, &settings, &files)?;
    let outcome = &run.search;
    // Per candidate an episode per training day.
    let rl_episodes = rl.map_or(0, |r| r.episodes);
    meta.training.episodes = outcome.episodes * a.days + rl_episodes;
    meta.training.updates = rl.map_or(0, |r| r.updates);
    meta.training.search_generations = outcome.generations;
    meta.training.search_episodes = outcome.episodes * a.days;
    meta.training.search_wall_time_s = outcome.wall_s;
    let learner = match rl {
        Some(_) => Some(rl_config(&a)?),
        None => None,
    };
    if let Some((r, trained)) = &stage {
        save_rl_actor(&scenario, &meta, r, trained, learner.as_ref(), &files)?;
    }
    meta.training.algorithm = algorithm(learner.as_ref(), a.generations > 0, run.kept);
    meta.evaluation = evaluate(&scenario, &meta, &run.weights)?;
    // The whole command: the days' bases, the stages, the validation and the
    // evaluation, not the search alone (that is `search_wall_time_s`).
    meta.training.wall_time_s = began.elapsed().as_secs_f64();
    Policy::save(&files.sidecar(), &meta, &run.weights)?;
    print_summary(&a, &name, rl, &run, &meta, &files)
}

/// The options a parser cannot check alone.
fn check(a: &Args) -> Result<()> {
    if !(a.min_gain.is_finite() && a.min_gain >= 0.0) {
        return Err(anyhow!(
            "--min-gain must be a finite number ≥ 0 (got {})",
            a.min_gain
        ));
    }
    if !(a.scale.is_finite() && a.scale > 0.0 && a.scale <= 2.0) {
        return Err(anyhow!("--scale must be in (0, 2] (got {})", a.scale));
    }
    if a.hidden.is_empty() || a.hidden.iter().any(|&h| h == 0 || h > 4096) {
        return Err(anyhow!("--hidden: widths must be 1..=4096, at least one"));
    }
    Ok(())
}

/// The residual's base and the family training's settings, from the
/// options.
fn family_settings(a: &Args, scenario: &crate::scenario::Scenario) -> (Residual, FamilySettings) {
    // A family whose hot spots move gets the forecasting base, which knows
    // their motion (docs/model.md, "Residual policies").
    let motion = scenario.config.crowd.spot_motion();
    let residual = Residual {
        base: format!(
            "planner:{}:{}",
            a.lead,
            if motion.is_some() {
                "forecast"
            } else {
                "observed"
            }
        ),
        scale: a.scale,
        motion,
    };
    let settings = FamilySettings {
        days: a.days as usize,
        first_day: a.first_day,
        validation_days: a.validation_days as usize,
        min_gain: a.min_gain,
        hidden: a.hidden.clone(),
        residual: residual.clone(),
        init_seed: a.seed,
        search: SearchSettings {
            generations: a.generations,
            directions: a.directions.max(1),
            sigma: a.sigma,
            step: 0.5,
            top: a.directions.clamp(1, 4),
            threads: a.threads,
            seed: a.seed,
            max_seconds: a.max_minutes * 60.0,
        },
    };
    (residual, settings)
}

/// The direct search over the training days from `from`, then the check
/// on the validation days, with its log written to NAME.search.csv.
fn search(
    a: &Args,
    days: &Days,
    meta: &PolicyMeta,
    start: &ActorWeights,
    from: &ActorWeights,
    settings: &FamilySettings,
    files: &Artifacts,
) -> Result<FamilyOutcome> {
    let log_path = files.search_log();
    if let Some(dir) = log_path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    }
    let mut log = std::io::BufWriter::new(
        std::fs::File::create(&log_path)
            .with_context(|| format!("{}: cannot create", log_path.display()))?,
    );
    writeln!(log, "generation,episodes,elapsed_s,score,generation_best")?;
    let bar = super::progress::bar(a.generations, &format!("tune {}", files.name()));
    let stop = AtomicBool::new(false);
    let mut io_error = None;
    let run = train(days, meta, start, from, settings, &stop, &mut |g| {
        bar.set_position(g.generation);
        if let Err(e) = writeln!(
            log,
            "{},{},{:.3},{},{}",
            g.generation, g.episodes, g.elapsed_s, g.score, g.generation_best
        ) {
            io_error.get_or_insert(e);
        }
    });
    bar.finish_and_clear();
    if let Some(e) = io_error {
        return Err(anyhow!("{}: {e}", log_path.display()));
    }
    log.flush()?;
    Ok(run)
}

/// The RL stage's trained actor saved on its own, as the policy NAME-rl
/// with its own figures.
fn save_rl_actor(
    scenario: &crate::scenario::Scenario,
    meta: &PolicyMeta,
    r: &RlSummary,
    trained: &ActorWeights,
    learner: Option<&crate::learn::TrainConfig>,
    files: &Artifacts,
) -> Result<()> {
    let rl_files = files.rl_stage();
    let mut m = meta.clone();
    m.name = rl_files.name().into();
    m.weights = rl_files.weights_file();
    m.training.episodes = r.episodes;
    m.training.updates = r.updates;
    m.training.wall_time_s = r.wall_s;
    m.training.search_generations = 0;
    m.training.search_episodes = 0;
    m.training.search_wall_time_s = 0.0;
    m.training.algorithm = format!("{} (its RL stage)", algorithm(learner, false, true));
    m.evaluation = evaluate(scenario, &m, trained)?;
    Policy::save(&rl_files.sidecar(), &m, trained)?;
    Ok(())
}

/// What the run did and where it went, on stdout.
fn print_summary(
    a: &Args,
    name: &str,
    rl: Option<RlSummary>,
    run: &FamilyOutcome,
    meta: &PolicyMeta,
    files: &Artifacts,
) -> Result<()> {
    let outcome = &run.search;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if let Some(r) = rl {
        outln!(
            out,
            "{name}: RL stage, {} episodes and {} updates in {:.0} s: its trained actor's mean ratio to the base over the training days {:.5}; {}",
            r.episodes,
            r.updates,
            r.wall_s,
            r.ratio,
            if r.improved {
                "the search starts from it"
            } else {
                "below the start: the search starts from the base"
            }
        );
    }
    outln!(
        out,
        "{name}: mean ratio to the base over {} training days {:.5} → {:.5} in {} generations ({:.0} s); on the file: SC {:.0} (passive {:.0})",
        a.days,
        outcome.start_score,
        outcome.score,
        outcome.generations,
        outcome.wall_s,
        meta.evaluation.score,
        meta.evaluation.passive_score
    );
    if let Some((searched, base)) = run.validation {
        outln!(
            out,
            "validation over {} days: trained {searched:.6}, untrained {base:.6}: {}",
            a.validation_days,
            if run.kept {
                "the training is kept"
            } else {
                "the training is not kept; the actor stays zero (the policy is its base)"
            }
        );
    }
    outln!(
        out,
        "wrote {} and {}",
        files.sidecar().display(),
        files.search_log().display()
    );
    if rl.is_some() {
        outln!(
            out,
            "wrote {} (the RL stage's trained actor) and {}",
            files.rl_stage().sidecar().display(),
            files.training_log().display()
        );
    }
    Ok(())
}
