//! After training: test the candidate agents, pick the best, measure it
//! against passive reaction, write the policy file; the episode log's format.

use std::path::Path;
use std::sync::Arc;

use super::config::TrainConfig;
use super::error::{ConfigError, TrainError};
use super::host::{EpisodeLog, RunResult, greedy};
use super::search::greedy_run;
use crate::control::optimum::{SearchConfig, static_optimum};
use crate::control::passive::Passive;
use crate::env::{Env, Status};
use crate::episode::run_episode;
use crate::measure::{episode_score, settled_level, transition_gain};
use crate::model::AccessModel;
use crate::policy::file::{
    ActionMeta, ActorMeta, EvalMeta, FORMAT, PolicyMeta, ScenarioRef, TrainingMeta, sha256_hex,
};
use crate::policy::{Actor, ActorWeights, Artifacts, Normalization, Policy, PolicyError};
use crate::scenario::Scenario;

/// The chosen agent and its figures.
#[derive(Debug, Clone)]
pub struct Chosen {
    /// Its weights.
    pub weights: Arc<ActorWeights>,
    /// Its evaluation.
    pub eval: EvalMeta,
    /// Served per epoch of its greedy episode.
    pub served: Vec<usize>,
    /// The direct search it came from, if any.
    pub search: Option<SearchSummary>,
}

/// What the direct search did, for the sidecar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSummary {
    /// Generations run.
    pub generations: u64,
    /// Episodes run.
    pub episodes: u64,
    /// Wall time, seconds.
    pub wall_s: f64,
}

/// The best of the candidates (and the last actor) by the episode score of
/// one greedy run: its score and weights.
pub fn best_candidate(
    scenario: &Scenario,
    cfg: &TrainConfig,
    run: &RunResult,
) -> (f64, Arc<ActorWeights>) {
    let config = &scenario.config;
    let norm = Normalization::for_scenario(config);
    let mut best: Option<(f64, Arc<ActorWeights>)> = None;
    for w in run
        .candidates
        .iter()
        .map(|c| &c.weights)
        .chain(std::iter::once(&run.last))
    {
        let (sc, _) = greedy(config, w, &norm, cfg);
        if best.as_ref().is_none_or(|b| sc > b.0) {
            best = Some((sc, Arc::clone(w)));
        }
    }
    best.expect("the last actor is always a candidate")
}

/// Evaluates `weights` greedily on `scenario` against passive reaction.
pub fn evaluate(
    scenario: &Scenario,
    cfg: &TrainConfig,
    weights: Arc<ActorWeights>,
    search: Option<SearchSummary>,
) -> Chosen {
    let config = &scenario.config;
    let norm = Normalization::for_scenario(config);
    let actor = Actor::new(&weights, &norm).expect("trained weights are valid");
    let mut env = Env::new(Arc::clone(config));
    let (served, changes) = greedy_run(&mut env, &actor, &cfg.eval_space(config));
    let p = &config.params;
    let score = episode_score(&served, p.beta, p.horizon);
    let passive = run_episode(&mut env, &mut Passive::default());
    let gain = transition_gain(&passive.served, &passive.changes, &served, &changes, p.beta);
    // The optimum for the UAVs serving at the end of the passive run.
    let serving_end = passive.frames.last().map_or(0, |f| {
        f.iter().filter(|u| u.status == Status::Serving).count()
    });
    let access = AccessModel::new(p);
    let users_end = env.users().to_vec();
    let optimum = static_optimum(
        &access,
        &users_end,
        serving_end,
        p.area_side,
        &SearchConfig::default(),
        None,
    )
    .served;
    Chosen {
        weights,
        search,
        served: served.clone(),
        eval: EvalMeta {
            score,
            final_served: *served.last().unwrap_or(&0),
            settled_served: settled_level(&served),
            optimum,
            passive_score: episode_score(&passive.served, p.beta, p.horizon),
            gain: gain.map(|g| g.gain),
            window: gain.map(|g| [g.from, g.to]),
        },
    }
}

/// The run's stages, e.g. `dagger+search` or `dagger+apc-td3+search`.
pub fn stages(cfg: &TrainConfig) -> String {
    let mut st = Vec::new();
    if cfg.demo_episodes > 0 {
        st.push("dagger".to_string());
    }
    if cfg.episodes > 0 {
        let rule = if cfg.td3 { "td3" } else { "ddpg" };
        st.push(match cfg.algorithm {
            crate::learn::Algorithm::Apc => format!("apc-{rule}"),
            crate::learn::Algorithm::Ddpg => rule.to_string(),
        });
    }
    if cfg.search_generations > 0 {
        st.push("search".into());
    }
    if st.is_empty() {
        "untrained".into()
    } else {
        st.join("+")
    }
}

/// Header of the per-episode CSV log.
pub const LOG_HEADER: &str = "episode,worker,actor_version,steps,reward,smoothed,noise_variance,updates,elapsed_s,test_score";

/// One row of the per-episode CSV log (no newline).
pub fn log_row(e: &EpisodeLog) -> String {
    format!(
        "{},{},{},{},{},{},{},{},{:.3},{}",
        e.episode,
        e.worker,
        e.actor_version,
        e.steps,
        e.reward,
        e.smoothed,
        e.noise_variance,
        e.updates,
        e.elapsed_s,
        e.test_score.map_or(String::new(), |s| s.to_string())
    )
}

/// The sidecar for `chosen`, trained on `scenario` with `cfg`.
pub fn policy_meta(
    name: &str,
    scenario: &Scenario,
    cfg: &TrainConfig,
    run: &RunResult,
    chosen: &Chosen,
    command: &str,
    commit: &str,
) -> Result<PolicyMeta, TrainError> {
    let config = &scenario.config;
    let n = config.uavs.len();
    let norm = Normalization::for_scenario(config);
    let bytes = std::fs::read(&scenario.path).map_err(|e| TrainError::Io {
        file: scenario.path.display().to_string(),
        reason: e.to_string(),
    })?;
    Ok(PolicyMeta {
        format: FORMAT.into(),
        name: name.into(),
        weights: Artifacts::named(name).weights_file(),
        scenario: ScenarioRef {
            name: scenario.name().into(),
            sha256: sha256_hex(&bytes),
            uavs: n,
            layout: config.layout,
            state_dim: config.layout.dim(n),
            action_dim: 2 * n,
        },
        normalization: norm,
        action: ActionMeta {
            d_max: config.params.d_max,
            edge: cfg.edge,
            decoding: cfg.decoding,
        },
        actor: ActorMeta {
            hidden: chosen.weights.hidden(),
        },
        training: TrainingMeta {
            command: command.into(),
            algorithm: stages(cfg),
            seed: cfg.seed,
            workers: cfg.worker_count(),
            episodes: run.log.len() as u64,
            updates: run.updates,
            wall_time_s: run.wall_s + chosen.search.as_ref().map_or(0.0, |s| s.wall_s),
            commit: commit.into(),
            search_generations: chosen.search.as_ref().map_or(0, |s| s.generations),
            search_episodes: chosen.search.as_ref().map_or(0, |s| s.episodes),
            search_wall_time_s: chosen.search.as_ref().map_or(0.0, |s| s.wall_s),
            hyperparameters: toml::Table::try_from(cfg)
                .map_err(|e| ConfigError::rule("", e.to_string()))?,
        },
        evaluation: chosen.eval.clone(),
        residual: None,
    })
}

/// Writes the policy (sidecar + weights) and returns it loaded back.
pub fn save(
    sidecar: &Path,
    meta: &PolicyMeta,
    weights: &ActorWeights,
) -> Result<Policy, PolicyError> {
    Policy::save(sidecar, meta, weights)?;
    Policy::load(sidecar)
}
