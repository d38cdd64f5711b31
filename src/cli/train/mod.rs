//! `uavreg train --scenario FILE --out policies/NAME [--workers K]
//! [--episodes N] [--seed S] [--algorithm apc|ddpg] [--paper] [--set k=v …]
//! [--checkpoint-minutes M]`, or `uavreg train --resume policies/NAME.ckpt
//! [--episodes N] [--set max_minutes=M]` to go on from a checkpoint.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use anyhow::{Context, Result, anyhow};
use indicatif::{ProgressBar, ProgressStyle};

use crate::learn::checkpoint::{self, Plan, Saved};
use crate::learn::config::TrainConfig;
use crate::learn::search::{SearchOutcome, SearchSettings, search};
use crate::learn::{export, host};
use crate::policy::{ActorWeights, Artifacts, Normalization, sha256_hex};
use crate::scenario::Scenario;

mod command;
mod search_stage;

use command::command_line;
use search_stage::direct_search;

/// Options of `train`. The same options, saved in a checkpoint, let
/// `--resume` go on with the run as it was started.
#[derive(Debug, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct Args {
    /// Scenario file (TOML); its `[train]` table overrides the defaults.
    #[arg(long, required_unless_present = "resume")]
    pub scenario: Option<PathBuf>,
    /// Output: writes OUT.toml (sidecar), OUT.safetensors and OUT.log.csv;
    /// checkpoints go to OUT.ckpt/.
    #[arg(long, required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Train on this day of the scenario's family (docs/model.md, "Families
    /// of days"; 0: the file as written). Held-out seeds are refused.
    #[arg(long, default_value_t = 0)]
    pub draw: u64,
    /// APC workers (default: one per core).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Episodes at most (on resuming: a new total).
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// `apc` (the paper) or `ddpg` (plain, one worker).
    #[arg(long)]
    pub algorithm: Option<String>,
    /// Start from the paper's exact settings instead of the defaults.
    #[arg(long)]
    pub paper: bool,
    /// Override any hyper-parameter, e.g. `--set tau=0.005` (repeatable).
    /// On resuming only `max_minutes` may be set.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub sets: Vec<String>,
    /// Minutes between checkpoints of fine-tuning into OUT.ckpt/ (one is
    /// also written when the run ends or is interrupted); 0: none.
    #[arg(long, default_value_t = 10.0)]
    pub checkpoint_minutes: f64,
    /// Go on from this checkpoint directory (OUT.ckpt), with the options
    /// the run was started with.
    #[arg(long, conflicts_with_all = ["scenario", "out", "draw", "workers", "seed", "algorithm", "paper"])]
    #[serde(skip)]
    pub resume: Option<PathBuf>,
}

impl Args {
    /// The scenario file (clap requires it unless resuming, and a resumed
    /// run's saved options hold it).
    fn scenario(&self) -> Result<&PathBuf> {
        self.scenario
            .as_ref()
            .ok_or_else(|| anyhow!("--scenario is required"))
    }

    /// The output name.
    fn out(&self) -> Result<&PathBuf> {
        self.out
            .as_ref()
            .ok_or_else(|| anyhow!("--out is required"))
    }
}

/// The options a checkpoint was started with, and the checkpoint, when
/// `a` resumes one; with `--episodes`, `--set max_minutes=` and `--set
/// patience=` of `a`. Those three only say where the run stops: up to that
/// point the resumed run is the one it continues (`since_best` is saved).
fn resumed(a: Args) -> Result<(Args, Option<Saved>)> {
    let Some(dir) = a.resume.clone() else {
        return Ok((a, None));
    };
    let saved = checkpoint::read(&dir).map_err(|e| anyhow!("--resume: {e}"))?;
    let mut b: Args = serde_json::from_value(saved.state.command.clone()).map_err(|e| {
        anyhow!(
            "--resume {}: the saved options do not parse: {e}",
            dir.display()
        )
    })?;
    for s in &a.sets {
        let name = set_key(s);
        if name != "max_minutes" && name != "patience" {
            return Err(anyhow!(
                "--resume: only --set max_minutes=M and --set patience=P may change ({s:?} would make another run)"
            ));
        }
    }
    replace_sets(&mut b.sets, a.sets);
    if a.episodes.is_some() {
        b.episodes = a.episodes;
    }
    b.checkpoint_minutes = a.checkpoint_minutes;
    b.resume = Some(dir);
    Ok((b, Some(saved)))
}

/// The setting a `--set KEY=VALUE` names.
fn set_key(s: &str) -> &str {
    s.split_once('=').map_or(s, |(k, _)| k).trim()
}

/// `sets` with each of `newer` in place of the earlier ones of its key, so
/// that a run resumed with a new budget has one `--set max_minutes` in its
/// sidecar's command, the one that held.
fn replace_sets(sets: &mut Vec<String>, newer: Vec<String>) {
    for s in newer {
        sets.retain(|old| set_key(old) != set_key(&s));
        sets.push(s);
    }
}

static STOP: AtomicBool = AtomicBool::new(false);
static HANDLER: OnceLock<()> = OnceLock::new();

/// The configuration: defaults (or the paper's), then the scenario's `[train]`
/// table, then the command line.
pub fn config(a: &Args, scenario: &Scenario) -> Result<TrainConfig> {
    let base = if a.paper {
        TrainConfig::paper()
    } else {
        TrainConfig::default()
    };
    let mut sets: Vec<String> = Vec::new();
    if let Some(t) = &scenario.file.train {
        for (k, v) in t {
            sets.push(format!("{k}={v}"));
        }
    }
    if let Some(w) = a.workers {
        sets.push(format!("workers={w}"));
    }
    if let Some(e) = a.episodes {
        sets.push(format!("episodes={e}"));
    }
    if let Some(s) = a.seed {
        sets.push(format!("seed={s}"));
    }
    if let Some(alg) = &a.algorithm {
        sets.push(format!("algorithm=\"{alg}\""));
    }
    sets.extend(a.sets.iter().cloned());
    base.with_overrides(&sets)
        .map_err(|e| anyhow!("{}: {e}", scenario.path.display()))
}

/// Trains, shows progress, writes the policy and its log.
pub fn run(a: Args) -> Result<()> {
    let (a, saved) = resumed(a)?;
    let (scenario, scenario_sha256, cfg) = prepare(&a, saved.as_ref())?;
    HANDLER.get_or_init(|| {
        let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    });
    let bar = progress_bar(cfg.episodes, "episode");
    let files = Artifacts::at(a.out()?).ok_or_else(|| anyhow!("--out: needs a file name"))?;
    let log_path = files.training_log();
    let mut log = open_log(&log_path, saved.as_ref())?;
    let plan = (a.checkpoint_minutes > 0.0).then(|| Plan {
        dir: a.resume.clone().unwrap_or_else(|| files.checkpoint()),
        every_s: a.checkpoint_minutes * 60.0,
        command: serde_json::to_value(&a).unwrap_or_default(),
        scenario_sha256,
    });
    let mut log_error = None;
    let mut best = f64::NEG_INFINITY;
    let mut progress = |e: &host::EpisodeLog| {
        if let Err(err) = writeln!(log, "{}", export::log_row(e)).and_then(|()| log.flush()) {
            log_error.get_or_insert(err);
        }
        if let Some(s) = e.test_score {
            best = best.max(s);
        }
        bar.set_position(e.episode);
        bar.set_message(format!(
            "reward(100) {:.3}, best test SC {best:.0}, updates {}",
            e.smoothed, e.updates
        ));
    };
    let config = Arc::clone(&scenario.config);
    let result = host::run_with(&config, &cfg, &STOP, &mut progress, plan, saved)?;
    bar.finish_and_clear();
    if let Some(err) = log_error {
        return Err(anyhow!("{}: cannot write: {err}", log_path.display()));
    }
    finish(&a, &scenario, &cfg, &result, &files)
}

/// The scenario (at the draw), its file's SHA-256, and the run's
/// configuration: a resumed run's saved one with the stopping overrides,
/// otherwise [`config`].
fn prepare(a: &Args, saved: Option<&Saved>) -> Result<(Scenario, String, TrainConfig)> {
    if a.draw >= crate::heldout::HELD_OUT_FIRST {
        return Err(anyhow!(
            "--draw {}: seeds from {} on are held-out days, which no training uses",
            a.draw,
            crate::heldout::HELD_OUT_FIRST
        ));
    }
    let scenario_path = a.scenario()?.clone();
    let scenario = super::load_draw(&scenario_path, a.draw)?;
    let scenario_sha256 = sha256_hex(
        &std::fs::read(&scenario_path)
            .with_context(|| format!("{}: cannot read", scenario_path.display()))?,
    );
    let cfg = match saved {
        Some(s) => {
            if s.state.scenario_sha256 != scenario_sha256 {
                return Err(anyhow!(
                    "--resume: {} changed since the checkpoint was written; resuming would train on another scenario",
                    scenario_path.display()
                ));
            }
            let mut sets = a.sets.clone();
            if let Some(e) = a.episodes {
                sets.push(format!("episodes={e}"));
            }
            s.state
                .config
                .with_overrides(&sets)
                .map_err(|e| anyhow!("--resume: {e}"))?
        }
        None => config(a, &scenario)?,
    };
    Ok((scenario, scenario_sha256, cfg))
}

/// A progress bar over `len` steps of `what`.
fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:30}}] {what} {{pos}}/{{len}} {{msg}} (ETA {{eta}})"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar
}

/// The episode log, created (with its folder) and headed; a resumed run's
/// episodes are written first. It is written as episodes finish, so an
/// interrupted run keeps it.
fn open_log(
    path: &std::path::Path,
    saved: Option<&Saved>,
) -> Result<std::io::BufWriter<std::fs::File>> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    let mut log = std::io::BufWriter::new(
        std::fs::File::create(path)
            .with_context(|| format!("{}: cannot create", path.display()))?,
    );
    writeln!(log, "{}", export::LOG_HEADER)?;
    if let Some(s) = saved {
        for e in &s.state.book.log {
            writeln!(log, "{}", export::log_row(e))?;
        }
        log.flush()?;
    }
    Ok(log)
}

/// After the learner: the best candidate, the direct search from it when
/// configured, the policy written with its sidecar, and what was done.
fn finish(
    a: &Args,
    scenario: &Scenario,
    cfg: &TrainConfig,
    result: &host::RunResult,
    files: &Artifacts,
) -> Result<()> {
    let (start_score, start) = export::best_candidate(scenario, cfg, result);
    let (weights, summary) = if cfg.search_generations > 0 {
        let searched = direct_search(a, scenario, cfg, &start, result.wall_s)?;
        println!(
            "direct search: SC {:.0} -> {:.0} in {} generations, {} episodes, {:.0} s",
            searched.start_score,
            searched.score,
            searched.generations,
            searched.episodes,
            searched.wall_s
        );
        debug_assert!(searched.score >= start_score);
        let summary = export::SearchSummary {
            generations: searched.generations,
            episodes: searched.episodes,
            wall_s: searched.wall_s,
        };
        (Arc::new(searched.weights), Some(summary))
    } else {
        (start, None)
    };
    let chosen = export::evaluate(scenario, cfg, weights, summary);
    let command = command_line(a, cfg)?;
    let meta = export::policy_meta(
        files.name(),
        scenario,
        cfg,
        result,
        &chosen,
        &command,
        &super::commit(),
    )?;
    let sidecar = files.sidecar();
    export::save(&sidecar, &meta, &chosen.weights)?;
    let e = &chosen.eval;
    println!(
        "{}: {} episodes, {} updates, {} steps in {:.0} s ({}); wrote {}",
        scenario.name(),
        result.log.len(),
        result.updates,
        result.steps,
        result.wall_s,
        result.stopped,
        sidecar.display()
    );
    println!(
        "greedy policy: SC {:.0} (passive {:.0}), settled {:.1} served of optimum {}{}",
        e.score,
        e.passive_score,
        e.settled_served,
        e.optimum,
        e.gain.map_or(String::new(), |g| format!(
            ", transition gain {:+.2}%",
            100.0 * g
        ))
    );
    if STOP.load(Ordering::SeqCst) {
        println!("interrupted: kept the best agent found so far");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::replace_sets;

    #[test]
    fn a_resumed_budget_replaces_the_earlier_one() {
        let mut sets = vec![
            "max_minutes=117".to_string(),
            "patience=200".to_string(),
            "edge=\"shorten\"".to_string(),
        ];
        replace_sets(&mut sets, vec!["max_minutes=273".into()]);
        replace_sets(
            &mut sets,
            vec![" max_minutes = 285".into(), "patience=300".into()],
        );
        assert_eq!(
            sets,
            ["edge=\"shorten\"", " max_minutes = 285", "patience=300"]
        );
    }
}
