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
    Days, FamilySettings, initial_weights, policy_from, residual_normalization, train,
};
use crate::learn::search::SearchSettings;
use crate::measure::{episode_score, settled_level, transition_gain};
use crate::model::AccessModel;
use crate::policy::file::{
    ActionMeta, ActorMeta, EvalMeta, FORMAT, ScenarioRef, TrainingMeta, sha256_hex,
};
use crate::policy::{Artifacts, Policy, PolicyMeta};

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

/// What the RL stage did, for the sidecar and the printout.
#[cfg_attr(not(feature = "train"), allow(dead_code))]
#[derive(Debug, Clone, Copy, PartialEq)]
struct RlSummary {
    episodes: u64,
    updates: u64,
    wall_s: f64,
    /// The mean ratio to the base over the training days of the stage's
    /// trained actor.
    ratio: f64,
    /// Whether it beats the start there (the search then starts from it).
    improved: bool,
}

/// Trains, writes the policy and prints where it went.
pub fn run(a: Args) -> Result<()> {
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
    let scenario = super::load(&a.scenario)?;
    let files = Artifacts::at(&a.out)
        .ok_or_else(|| anyhow!("--out {}: needs a file name", a.out.display()))?;
    let name = files.name().to_string();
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
    let mut meta = sidecar(&a, &scenario, &name, residual)?;
    let n = scenario.config.uavs.len();
    let start = initial_weights(meta.state_dim(), &a.hidden, 2 * n, a.seed);
    let days = Days::draw(&scenario, &settings)?;
    let (from, stage) = rl_stage(&a, &scenario, &meta, &days, &start, &files)?;
    let rl = stage.as_ref().map(|(r, _)| *r);
    let log_path = files.search_log();
    if let Some(dir) = log_path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    }
    let mut log = std::io::BufWriter::new(
        std::fs::File::create(&log_path)
            .with_context(|| format!("{}: cannot create", log_path.display()))?,
    );
    writeln!(log, "generation,episodes,elapsed_s,score,generation_best")?;
    let bar = super::progress::bar(a.generations, &format!("tune {name}"));
    let stop = AtomicBool::new(false);
    let mut io_error = None;
    let run = train(&days, &meta, &start, &from, &settings, &stop, &mut |g| {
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
    let outcome = &run.search;
    // Per candidate an episode per training day.
    let rl_episodes = rl.map_or(0, |r| r.episodes);
    meta.training.episodes = outcome.episodes * a.days + rl_episodes;
    meta.training.updates = rl.map_or(0, |r| r.updates);
    meta.training.search_generations = outcome.generations;
    meta.training.search_episodes = outcome.episodes * a.days;
    meta.training.search_wall_time_s = outcome.wall_s;
    meta.training.wall_time_s = outcome.wall_s + rl.map_or(0.0, |r| r.wall_s);
    let kept = run.kept;
    let learner = match rl {
        Some(_) => Some(rl_config(&a)?),
        None => None,
    };
    let rl_files = files.rl_stage();
    if let Some((r, trained)) = &stage {
        // The RL stage's trained actor on its own, with its own figures.
        let mut m = meta.clone();
        m.name = rl_files.name().into();
        m.weights = rl_files.weights_file();
        m.training.episodes = r.episodes;
        m.training.updates = r.updates;
        m.training.wall_time_s = r.wall_s;
        m.training.search_generations = 0;
        m.training.search_episodes = 0;
        m.training.search_wall_time_s = 0.0;
        m.training.algorithm = format!(
            "{} (its RL stage)",
            algorithm(learner.as_ref(), false, true)
        );
        m.evaluation = evaluate(&scenario, &m, trained)?;
        Policy::save(&rl_files.sidecar(), &m, trained)?;
    }
    meta.training.algorithm = algorithm(learner.as_ref(), a.generations > 0, kept);
    meta.evaluation = evaluate(&scenario, &meta, &run.weights)?;
    let sidecar = files.sidecar();
    Policy::save(&sidecar, &meta, &run.weights)?;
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
            if kept {
                "the training is kept"
            } else {
                "the training is not kept; the actor stays zero (the policy is its base)"
            }
        );
    }
    outln!(
        out,
        "wrote {} and {}",
        sidecar.display(),
        log_path.display()
    );
    if rl.is_some() {
        outln!(
            out,
            "wrote {} (the RL stage's trained actor) and {}",
            rl_files.sidecar().display(),
            files.training_log().display()
        );
    }
    Ok(())
}

/// The sidecar before training: shape, normalisation, provenance.
fn sidecar(
    a: &Args,
    scenario: &crate::scenario::Scenario,
    name: &str,
    residual: Residual,
) -> Result<PolicyMeta> {
    let c = &scenario.config;
    let n = c.uavs.len();
    let bytes = std::fs::read(&scenario.path)
        .with_context(|| format!("{}: cannot read", scenario.path.display()))?;
    let mut hyper = toml::Table::new();
    hyper.insert("days".into(), (a.days as i64).into());
    hyper.insert("first_day".into(), (a.first_day as i64).into());
    hyper.insert("validation_days".into(), (a.validation_days as i64).into());
    hyper.insert("min_gain".into(), a.min_gain.into());
    hyper.insert("lead".into(), i64::from(a.lead).into());
    hyper.insert("scale".into(), a.scale.into());
    hyper.insert(
        "hidden".into(),
        toml::Value::Array(a.hidden.iter().map(|&h| (h as i64).into()).collect()),
    );
    hyper.insert("generations".into(), (a.generations as i64).into());
    hyper.insert("directions".into(), (a.directions as i64).into());
    hyper.insert("sigma".into(), a.sigma.into());
    hyper.insert("max_minutes".into(), a.max_minutes.into());
    hyper.insert("rl_episodes".into(), (a.rl_episodes as i64).into());
    if a.rl_episodes > 0 {
        hyper.insert("rl".into(), rl_table(a)?.into());
    }
    let mut meta = PolicyMeta {
        format: FORMAT.into(),
        name: name.into(),
        weights: Artifacts::named(name).weights_file(),
        scenario: ScenarioRef {
            name: scenario.name().into(),
            sha256: sha256_hex(&bytes),
            uavs: n,
            layout: c.layout,
            state_dim: 0,
            action_dim: 2 * n,
        },
        normalization: residual_normalization(scenario),
        action: ActionMeta {
            d_max: c.params.d_max,
            edge: EdgeRule::Shorten,
            decoding: ActionDecoding::Cartesian,
        },
        actor: ActorMeta {
            hidden: a.hidden.clone(),
        },
        training: TrainingMeta {
            command: command_line(a),
            algorithm: "residual+family-search".into(),
            seed: a.seed,
            workers: 1,
            commit: super::commit(),
            hyperparameters: hyper,
            ..Default::default()
        },
        evaluation: EvalMeta::default(),
        residual: Some(residual),
    };
    meta.scenario.state_dim = meta.state_dim();
    Ok(meta)
}

/// The policy's figures on the file as written (draw 0), beside passive's.
fn evaluate(
    scenario: &crate::scenario::Scenario,
    meta: &PolicyMeta,
    weights: &crate::policy::ActorWeights,
) -> Result<EvalMeta> {
    let policy =
        policy_from(meta, weights).ok_or_else(|| anyhow!("the searched weights do not run"))?;
    let mut env = Env::new(scenario.config.clone());
    let p = &scenario.config.params;
    let ep = run_episode(&mut env, &mut PolicyController::new(policy));
    let passive = run_episode(&mut env, &mut Passive::default());
    let serving_end = passive.frames.last().map_or(0, |f| {
        f.iter().filter(|u| u.status == Status::Serving).count()
    });
    let optimum = static_optimum(
        &AccessModel::new(p),
        env.users(),
        serving_end,
        p.area_side,
        &SearchConfig::default(),
        None,
    )
    .served;
    let gain = transition_gain(
        &passive.served,
        &passive.changes,
        &ep.served,
        &ep.changes,
        p.beta,
    );
    Ok(EvalMeta {
        score: episode_score(&ep.served, p.beta, p.horizon),
        final_served: *ep.served.last().unwrap_or(&0),
        settled_served: settled_level(&ep.served),
        optimum,
        passive_score: episode_score(&passive.served, p.beta, p.horizon),
        gain: gain.map(|g| g.gain),
        window: gain.map(|g| [g.from, g.to]),
    })
}

/// The command that reproduces this run, every option written out.
fn command_line(a: &Args) -> String {
    let hidden: Vec<String> = a.hidden.iter().map(usize::to_string).collect();
    let rl: String = if a.rl_episodes > 0 {
        std::iter::once(format!(" --rl-episodes {}", a.rl_episodes))
            .chain(a.rl_set.iter().map(|s| format!(" --rl-set {s}")))
            .collect()
    } else {
        String::new()
    };
    format!(
        "uavreg tune --scenario {} --out {} --days {} --first-day {} --validation-days {} --min-gain {} --seed {} --lead {} --scale {} --hidden {} --generations {} --directions {} --sigma {} --max-minutes {}{rl}",
        a.scenario.display(),
        a.out.display(),
        a.days,
        a.first_day,
        a.validation_days,
        a.min_gain,
        a.seed,
        a.lead,
        a.scale,
        hidden.join(","),
        a.generations,
        a.directions,
        a.sigma,
        a.max_minutes
    )
}

/// The sidecar's `algorithm`: the stages run (`rl`: the RL stage's
/// config, if it ran), and whether validation kept what they trained.
fn algorithm(rl: Option<&crate::learn::TrainConfig>, search: bool, kept: bool) -> String {
    let learner = rl.map(|c| {
        format!(
            "+family-{}-{}",
            if c.td3 { "td3" } else { "ddpg" },
            match c.algorithm {
                crate::learn::Algorithm::Apc => "apc",
                crate::learn::Algorithm::Ddpg => "plain",
            }
        )
    });
    let stages = format!(
        "residual{}{}",
        learner.as_deref().unwrap_or(""),
        if search || rl.is_none() {
            "+family-search"
        } else {
            ""
        }
    );
    if kept {
        stages
    } else {
        format!(
            "residual ({} not kept)",
            if rl.is_some() { "training" } else { "search" }
        )
    }
}

/// The RL stage's hyper-parameters: `TrainConfig::family_stage` with
/// `--rl-set` over them.
fn rl_config(a: &Args) -> Result<crate::learn::TrainConfig> {
    crate::learn::TrainConfig::family_stage(a.seed, a.rl_episodes, &a.hidden)
        .with_overrides(&a.rl_set)
        .map_err(|e| anyhow!("--rl-set: {}", e.message))
}

/// The RL stage's hyper-parameters as a TOML table, for the sidecar.
fn rl_table(a: &Args) -> Result<toml::Table> {
    toml::Table::try_from(rl_config(a)?).map_err(|e| anyhow!("--rl-set: {e}"))
}

/// The RL stage: the trainer over the training days from `start`; gives
/// the actor the search starts from (the stage's trained actor if it beats
/// the start on the training days, else the start), what the stage did and
/// its trained actor (the best of its tested actors and its last one, on
/// the training days). It writes the stage's episode log.
#[cfg(feature = "train")]
fn rl_stage(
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
    let bar = super::progress::bar(a.rl_episodes, &format!("tune {} (RL)", files.name()));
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
fn rl_stage(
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
