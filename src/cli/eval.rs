//! `uavreg eval --scenario FILE --controller hold|passive|… [--json] [--csv OUT]
//! [--compare passive] [--draw SEED | --draws N --seed S]`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::SearchArgs;
use crate::control::Controller;
use crate::control::guard::{GuardConfig, Guarded, Switch as GuardSwitch};
use crate::control::optimum::SearchConfig;
use crate::control::passive::Passive;
use crate::control::schedule::{ScheduleController, Switch};
use crate::control::trained::PolicyController;
use crate::env::{Env, default_names};
use crate::episode::{Episode, run_episode_observed};
use crate::measure::{TransitionGain, episode_score, transition_gain};
use crate::policy::file::sha256_hex;
use crate::policy::{Policy, Schedule};
use crate::scenario::Scenario;

/// Options of `eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Controller: `hold`, `passive`, `planner[:LEAD[:sweep]]` (proactive,
    /// LEAD epochs ahead, default 2; `sweep`: the next UAV to quit sweeps
    /// across its place), `policy:FILE` (a policy sidecar) or
    /// `schedule:FILE` (a policy schedule, one policy per lineup change).
    #[arg(long)]
    pub controller: String,
    /// Also run this controller and report the transition gain over it
    /// (only `passive`).
    #[arg(long)]
    pub compare: Option<String>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write one row per epoch (epoch, served, score, x/y/E/H/status per UAV).
    #[arg(long, value_name = "OUT")]
    pub csv: Option<PathBuf>,
    /// The day of the scenario's family to run (docs/model.md, "Families of
    /// days"; 0: the file as written).
    #[arg(long, default_value_t = 0, conflicts_with = "draws")]
    pub draw: u64,
    /// Score this many days of the family instead of one: the controller,
    /// passive reaction and `planner:1` on each, summarised per controller.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub draws: Option<u64>,
    /// First draw seed of `--draws` (days SEED, SEED+1, …; ≥ 1: seed 0 is
    /// the file itself). The default is the first held-out seed, which no
    /// training uses.
    #[arg(long, default_value_t = crate::heldout::HELD_OUT_FIRST, requires = "draws",
          value_parser = clap::value_parser!(u64).range(1..))]
    pub seed: u64,
    /// With `--draws`: also score this controller on the same days (after
    /// the controller and its guarded run), to compare several on one set
    /// of days; repeatable.
    #[arg(long = "with", value_name = "CONTROLLER", requires = "draws")]
    pub with: Vec<String>,
    /// Run the controller under the runtime guard: passive reaction takes
    /// over when the controller's commands predict fewer served users
    /// (docs/model.md, "The runtime guard").
    #[arg(long)]
    pub guard: bool,
    /// The guard's margin, users.
    #[arg(long, default_value_t = GuardConfig::default().margin, requires = "guard")]
    pub guard_margin: f64,
    /// The guard's epochs in a row of falling short.
    #[arg(long, default_value_t = GuardConfig::default().epochs, requires = "guard",
          value_parser = clap::value_parser!(u32).range(1..=100))]
    pub guard_epochs: u32,
    #[command(flatten)]
    pub search: SearchArgs,
}

impl Args {
    /// The guard's configuration, when `--guard` is given.
    pub fn guard_config(&self) -> Option<GuardConfig> {
        self.guard.then_some(GuardConfig {
            margin: self.guard_margin,
            epochs: self.guard_epochs,
        })
    }
}

/// Builds a controller from its command-line name; a policy is checked
/// against `scenario` (a misfit is refused, another file hash warns).
pub fn controller(
    spec: &str,
    search: SearchConfig,
    scenario: &Scenario,
) -> Result<Box<dyn Controller>> {
    if let Some(file) = spec.strip_prefix("policy:") {
        let policy = Policy::load(Path::new(file))?;
        let hash = std::fs::read(&scenario.path).ok().map(|b| sha256_hex(&b));
        if let Some(w) = policy.check_fits(&scenario.config, hash.as_deref())? {
            eprintln!("uavreg: warning: {w}");
        }
        return Ok(Box::new(PolicyController::new(policy)));
    }
    if let Some(file) = spec.strip_prefix("schedule:") {
        return Ok(Box::new(schedule(Path::new(file), scenario)?));
    }
    let known = ["hold", "passive", "planner"];
    if !known.contains(&spec.split(':').next().unwrap_or("")) {
        bail!(
            "--controller: unknown controller `{spec}` (expected hold, passive, planner[:LEAD[:sweep]], policy:FILE or schedule:FILE)"
        );
    }
    crate::control::model_based(spec, search)
        .map(|c| c as Box<dyn Controller>)
        .map_err(|e| anyhow::anyhow!("--controller {e}"))
}

/// A schedule checked against `scenario`'s fleet (`uav1..uavN`).
pub fn schedule(file: &Path, scenario: &Scenario) -> Result<ScheduleController> {
    let schedule = Schedule::load(file)?;
    let names = default_names(scenario.config.uavs.len());
    schedule.check(&scenario.config, &names)?;
    Ok(ScheduleController::new(&schedule, names))
}

fn write_csv(path: &PathBuf, ep: &Episode, beta: f64) -> Result<()> {
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(path)
            .with_context(|| format!("{}: cannot create", path.display()))?,
    );
    let n = ep.frames.first().map_or(0, Vec::len);
    let mut header = vec!["epoch".to_string(), "served".into(), "score".into()];
    for i in 1..=n {
        for k in ["x", "y", "E", "H", "status"] {
            header.push(format!("{k}{i}"));
        }
    }
    writeln!(f, "{}", header.join(","))?;
    for (t, (served, uavs)) in ep.served.iter().zip(&ep.frames).enumerate() {
        write!(f, "{t},{served},{}", (*served as f64).powf(beta))?;
        for u in uavs {
            write!(
                f,
                ",{},{},{},{},{}",
                u.pos.x,
                u.pos.y,
                u.energy,
                u.altitude,
                u.status.name()
            )?;
        }
        writeln!(f)?;
    }
    f.flush()
        .with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(())
}

/// Runs the episode and prints its score, served counts and changes.
pub fn run(a: Args) -> Result<()> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if let Some(n) = a.draws {
        return super::eval_draws::run(&a, n, out);
    }
    let s = super::load_draw(&a.scenario, a.draw)?;
    let search = a.search.config();
    // A schedule is kept by its type, to report its stage switches.
    let mut scheduled = match a.controller.strip_prefix("schedule:") {
        Some(file) => Some(schedule(Path::new(file), &s)?),
        None => None,
    };
    if scheduled.is_some() && a.guard {
        bail!("--guard: a schedule is not guarded (give one controller)");
    }
    let mut other = match scheduled {
        Some(_) => None,
        None => {
            let c = controller(&a.controller, search, &s)?;
            Some(match a.guard_config() {
                Some(g) => Box::new(Guarded::new(c, g)) as Box<dyn Controller>,
                None => c,
            })
        }
    };
    let ctrl: &mut dyn Controller = match (&mut scheduled, &mut other) {
        (Some(c), _) => c,
        (None, Some(c)) => c.as_mut(),
        (None, None) => unreachable!("one controller is built"),
    };
    let base = match a.compare.as_deref() {
        None => None,
        Some("passive") => Some(Passive::new(search)),
        Some(other) => bail!("--compare: only `passive` is supported (got `{other}`)"),
    };
    let p = &s.config.params;
    let mut env = Env::new(s.config.clone());
    let horizon = u64::from(p.horizon);
    let bar = super::progress::bar(horizon, &format!("eval {}", a.controller));
    let ep = run_episode_observed(&mut env, ctrl, &mut |t| bar.set_position(u64::from(t)));
    bar.finish_and_clear();
    let guard = ctrl.guard_switches().to_vec();
    let switches: Option<Vec<Switch>> = scheduled.as_ref().map(|c| c.runner().switches().to_vec());
    let score = episode_score(&ep.served, p.beta, p.horizon);
    let gain = base.map(|passive| compared_gain(&mut env, passive, &ep));
    if let Some(path) = &a.csv {
        write_csv(path, &ep, p.beta)?;
    }
    let switches = switches.as_deref().zip(scheduled.as_ref());
    if a.json {
        let mut o = as_json(s.name(), &ep, score, gain, switches);
        o["draw"] = json!(s.draw);
        if a.guard {
            o["guard"] = json!(guard);
        }
        outln!(out, "{o}");
        return Ok(());
    }
    if s.draw != 0 {
        outln!(out, "draw {} of the {} family", s.draw, s.name());
    }
    print_guard(&mut out, &guard)?;
    print_text(out, s.name(), &ep, score, gain, switches)
}

/// The transition gain of `ep` over passive reaction's episode in `env`
/// (`--compare passive`).
fn compared_gain(env: &mut Env, mut passive: Passive, ep: &Episode) -> Option<TransitionGain> {
    let horizon = u64::from(env.config().params.horizon);
    let bar = super::progress::bar(horizon, "eval passive (for --compare)");
    let pe = run_episode_observed(env, &mut passive, &mut |t| bar.set_position(u64::from(t)));
    bar.finish_and_clear();
    let beta = env.config().params.beta;
    transition_gain(&pe.served, &pe.changes, &ep.served, &ep.changes, beta)
}

/// A line per guard hand-over.
fn print_guard(mut out: impl Write, guard: &[GuardSwitch]) -> Result<()> {
    for g in guard {
        match g.reason {
            Some(r) => outln!(
                out,
                "epoch {}: passive reaction takes over ({r:?}; predicted {} vs passive's {})",
                g.epoch,
                g.predicted.0,
                g.predicted.1
            ),
            None => outln!(
                out,
                "epoch {}: the lineup changed, the policy is back in charge",
                g.epoch
            ),
        }
    }
    Ok(())
}

type Gain = Option<Option<crate::measure::TransitionGain>>;
type Switches<'a> = Option<(&'a [Switch], &'a ScheduleController)>;

/// The run as one JSON object (`--json`).
fn as_json(
    name: &str,
    ep: &Episode,
    score: f64,
    gain: Gain,
    switches: Switches<'_>,
) -> serde_json::Value {
    let mut o = json!({
        "scenario": name,
        "controller": ep.controller,
        "score": score,
        "served": ep.served,
        "changes": ep.changes,
        "terminated": ep.terminated_at,
    });
    if let Some(g) = gain {
        o["gain"] = json!(g.map(|g| g.gain));
        o["transition"] = json!(g);
    }
    if let Some((sw, c)) = switches {
        o["switches"] =
            json!(sw
            .iter()
            .map(|w| json!({
                "epoch": w.epoch,
                "stage": w.stage + 1,
                "policy": c.runner().stages()[w.stage].label(),
                "slots": w.slots.iter().map(|&i| format!("uav{}", i + 1)).collect::<Vec<_>>(),
            }))
            .collect::<Vec<_>>());
    }
    o
}

/// The run as text: score, changes, switches, served users, gain.
fn print_text(
    mut out: impl Write,
    name: &str,
    ep: &Episode,
    score: f64,
    gain: Gain,
    switches: Switches<'_>,
) -> Result<()> {
    outln!(
        out,
        "{} with {}: score SC = {score:.0} over epochs 1..{} (mean served {:.2})",
        name,
        ep.controller,
        ep.served.len() - 1,
        ep.served[1..].iter().sum::<usize>() as f64 / (ep.served.len() - 1).max(1) as f64
    );
    let changes: Vec<String> = ep.changes.iter().map(u32::to_string).collect();
    outln!(
        out,
        "lineup changes at epochs: {}",
        if changes.is_empty() {
            "none".into()
        } else {
            changes.join(", ")
        }
    );
    if let Some(t) = ep.terminated_at {
        outln!(out, "terminated at epoch {t}: a move left the area");
    }
    if let Some((sw, c)) = switches {
        for w in sw {
            let slots: Vec<String> = w.slots.iter().map(|&i| format!("uav{}", i + 1)).collect();
            outln!(
                out,
                "epoch {}: stage {} ({}) with slots [{}]",
                w.epoch,
                w.stage + 1,
                c.runner().stages()[w.stage].label(),
                slots.join(", ")
            );
        }
    }
    super::write_served(&mut out, &ep.served)?;
    match gain {
        None => {}
        Some(None) => outln!(
            out,
            "transition gain vs passive: none (no lineup change in one of the runs)"
        ),
        Some(Some(g)) => outln!(
            out,
            "transition gain vs passive: {:+.2}% over epochs {}..{} (change at {} vs passive's {}, settles after {} vs {}; SC {:.0} vs {:.0})",
            100.0 * g.gain,
            g.from,
            g.to,
            g.controller.change_epoch,
            g.passive.change_epoch,
            g.controller.settle,
            g.passive.settle,
            g.score,
            g.passive_score
        ),
    }
    Ok(())
}
