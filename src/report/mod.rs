//! `uavreg report`: regenerates the results page from the shipped policies,
//! their logs and the experiment tables in `results/` — our numbers beside
//! the paper's — as Markdown with SVG figures. One function per section of
//! the page.

mod chain;
mod dynamic;
mod experiments;
pub mod heldout;
mod heldout_ablation;
mod learner;
pub mod plot;
mod shipped;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use plot::{PlotError, Series};

use dynamic::dynamic_users;
use experiments::{ablation, mean_sd, network_size};
use shipped::shipped;

use crate::control::Controller;
use crate::control::optimum::{SearchConfig, static_optimum};
use crate::control::passive::Passive;
use crate::control::planner::Planner;
use crate::control::trained::PolicyController;
use crate::env::{Env, Status};
use crate::episode::{Episode, run_episode};
use crate::measure::{TransitionGain, episode_score, settled_level, transition_gain};
use crate::model::AccessModel;
use crate::policy::{Artifacts, Policy, PolicyError};
use crate::scenario::{Entry, Kind, Scenario, ScenarioError, entry_of};

/// Why the page could not be built. One line each.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A name that is not in the scenario table.
    #[error("{0}: not a scenario of the table")]
    Unknown(String),
    /// A scenario file.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A shipped policy.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// A shipped policy schedule.
    #[error(transparent)]
    Schedule(#[from] crate::policy::ScheduleError),
    /// A figure.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// Writing the page or its folder.
    #[error("{file}: {reason}")]
    Io {
        /// The file or folder.
        file: String,
        /// What went wrong.
        reason: String,
    },
}

impl ReportError {
    fn io(path: &Path, e: std::io::Error) -> Self {
        Self::Io {
            file: path.display().to_string(),
            reason: e.to_string(),
        }
    }
}

/// The paper's Table 2 (static optimum per N).
const PAPER_STATIC: [(usize, usize); 4] = [(3, 56), (4, 71), (5, 80), (6, 88)];

/// Where the inputs are and where the page goes.
#[derive(Debug, Clone)]
pub struct Inputs {
    /// Scenario files, `NAME.toml`.
    pub scenarios: PathBuf,
    /// Policies, `NAME.toml` + `NAME.safetensors` + logs.
    pub policies: PathBuf,
    /// Output folder: `README.md`, `fig/*.svg`, and the experiment tables
    /// it reads (`ablation.csv`, `network-size.csv`).
    pub out: PathBuf,
}

/// One scenario's runs.
struct Row {
    entry: Entry,
    scenario: Scenario,
    passive: Episode,
    planner: Episode,
    sweeper: Episode,
    policy: Option<(Policy, Episode)>,
}

impl Row {
    fn sc(&self, ep: &Episode) -> f64 {
        let p = &self.scenario.config.params;
        episode_score(&ep.served, p.beta, p.horizon)
    }

    /// The better of the two model-based planners by episode score.
    fn best_planner(&self) -> (&'static str, &Episode) {
        if self.sc(&self.sweeper) > self.sc(&self.planner) {
            ("planner:1:sweep", &self.sweeper)
        } else {
            ("planner:1", &self.planner)
        }
    }

    fn gain(&self, ep: &Episode) -> Option<TransitionGain> {
        let beta = self.scenario.config.params.beta;
        transition_gain(
            &self.passive.served,
            &self.passive.changes,
            &ep.served,
            &ep.changes,
            beta,
        )
    }

    /// The static optima of the UAVs serving before and after the change
    /// (for the largest possible gain).
    /// The static optimum's served count of the fleet at the start.
    fn static_optimum(&self) -> usize {
        let c = &self.scenario.config;
        static_optimum(
            &AccessModel::new(&c.params),
            c.crowd.initial(),
            c.uavs.len(),
            c.params.area_side,
            &SearchConfig::default(),
            None,
        )
        .served
    }

    fn optima_around_change(&self) -> (usize, usize) {
        let c = &self.scenario.config;
        let p = &c.params;
        let access = AccessModel::new(p);
        let count =
            |f: &[crate::env::Uav]| f.iter().filter(|u| u.status == Status::Serving).count();
        let t = self.passive.changes.first().copied().unwrap_or(0) as usize;
        let before = count(&self.passive.frames[t.saturating_sub(1)]);
        let after = count(&self.passive.frames[t.min(self.passive.frames.len() - 1)]);
        let opt = |k: usize| {
            static_optimum(
                &access,
                c.crowd.initial(),
                k,
                p.area_side,
                &SearchConfig::default(),
                None,
            )
            .served
        };
        (opt(before), opt(after))
    }
}

fn served_series(label: &str, served: &[usize]) -> Series {
    Series {
        label: label.into(),
        points: served
            .iter()
            .enumerate()
            .map(|(t, &n)| (t as f64, n as f64))
            .collect(),
        band: Vec::new(),
    }
}

/// Rows of a CSV file with a header, as string fields; `None` when absent.
fn read_csv(path: &Path) -> Option<Vec<Vec<String>>> {
    let text = std::fs::read_to_string(path).ok()?;
    Some(
        text.lines()
            .skip(1)
            .filter(|l| !l.trim().is_empty())
            .map(|l| l.split(',').map(|f| f.trim().to_string()).collect())
            .collect(),
    )
}

fn run_row(name: &str, inputs: &Inputs) -> Result<Row, ReportError> {
    let entry = *entry_of(name).ok_or_else(|| ReportError::Unknown(name.to_string()))?;
    let scenario = Scenario::load(&inputs.scenarios.join(format!("{name}.toml")))?;
    let mut env = Env::new(Arc::clone(&scenario.config));
    let passive = run_episode(&mut env, &mut Passive::default());
    let planner = run_episode(&mut env, &mut Planner::new(1, SearchConfig::default()));
    let sweeper = run_episode(
        &mut env,
        &mut Planner::new(1, SearchConfig::default()).sweeping(),
    );
    let side = Artifacts::new(&inputs.policies, name).sidecar();
    let policy = if side.exists() {
        let p = Policy::load(&side)?;
        p.check_fits(&scenario.config, None)?;
        let mut c = PolicyController::new(p.clone());
        let ep = run_episode(&mut env, &mut c as &mut dyn Controller);
        Some((p, ep))
    } else {
        None
    };
    Ok(Row {
        entry,
        scenario,
        passive,
        planner,
        sweeper,
        policy,
    })
}

/// Builds the page; returns its path.
pub fn build(inputs: &Inputs, names: &[&str]) -> Result<PathBuf, ReportError> {
    let fig = inputs.out.join("fig");
    std::fs::create_dir_all(&fig).map_err(|e| ReportError::io(&fig, e))?;
    let rows: Vec<Row> = names
        .iter()
        .map(|n| run_row(n, inputs))
        .collect::<Result<_, _>>()?;
    let mut md = String::new();
    intro(&mut md);
    heldout::section(&mut md, &inputs.out, &fig)?;
    episode_scores(&mut md, &rows);
    transitions(&mut md, &rows, &fig)?;
    static_optimum_table(&mut md, &rows);
    heldout_ablation::section(&mut md, &inputs.out, &["quit-n5", "join-n4"]);
    ablation(&mut md, &inputs.out);
    network_size(&mut md, &inputs.out);
    learner::section(&mut md, &rows, &inputs.out, &fig)?;
    dynamic_users(&mut md, &rows, &fig)?;
    chain::section(&mut md, inputs, &fig)?;
    shipped(&mut md, &rows, inputs);
    let page = inputs.out.join("README.md");
    std::fs::write(&page, md).map_err(|e| ReportError::io(&page, e))?;
    Ok(page)
}

fn intro(w: &mut String) {
    let _ = writeln!(
        w,
        "# Results\n\nRegenerated by `uavreg report` from `policies/`, `bringup/scenarios/` and the experiment tables beside this page. SC = Σ_{{t=1}}^{{100}} n_t², the paper's objective (its Eq. 1). *passive* is passive reaction, which tracks the static optimum of the UAVs serving now and flies there only after a change (the paper's passive relocates after the change too; ours starts from the known optimum, so it is probably the stronger of the two). *planner* is our model-based proactive controller (lead 1); *sweeping planner* the same with the next UAV to quit sweeping d_max across its place each slot, which costs less than hovering and delays its quit. *policy* is the shipped policy: a residual policy on the observed planner, which sees only what a ground station sees (the UAVs and the users now; on the dyn-* families also the family's hot-spot motion, from which it forecasts the users), its correction trained over training days of the family, by the paper's learner (TD3 in the APC structure) and then a direct search, and kept only where it beats the base on validation days (see \"How the shipped policies were made\" at the end).\n"
    );
}

/// Section 1. The primary measure: every scenario's episode score.
fn episode_scores(w: &mut String, rows: &[Row]) {
    let _ = writeln!(
        w,
        "## The scenario files as written (the paper's setting)\n\nEach scenario file is one day of its family (draw 0). The episode score on it alone proves little: a policy could be fitted to that one day. A policy meets this table's target when it scores at least passive reaction and at least 99% of the better planner.\n\n| scenario | passive | planner | sweeping planner | policy | policy / passive | policy / best planner | target | beats the planner |\n|---|---|---|---|---|---|---|---|---|"
    );
    let (mut met, mut beats, mut total) = (0, 0, 0);
    for r in rows {
        let passive = r.sc(&r.passive);
        let (_, best) = r.best_planner();
        let best = r.sc(best);
        let Some((_, ep)) = &r.policy else {
            continue;
        };
        total += 1;
        let pol = r.sc(ep);
        let ok = pol >= passive && pol >= 0.99 * best;
        met += usize::from(ok);
        beats += usize::from(pol > best);
        let _ = writeln!(
            w,
            "| {} | {passive:.0} | {:.0} | {:.0} | {pol:.0} | {:.2}% | {:.2}% | {} | {} |",
            r.entry.name,
            r.sc(&r.planner),
            r.sc(&r.sweeper),
            100.0 * pol / passive,
            100.0 * pol / best,
            if ok { "met" } else { "**missed**" },
            if pol > best { "yes" } else { "no" }
        );
    }
    let _ = writeln!(
        w,
        "\nTarget met in {met} of {total} scenarios; the policy beats the better planner in {beats}.\n"
    );
}

/// Section 2. Quit and join: transition gains over docs/model.md's window, the
/// bound, the paper's claim, and the epoch-wise curves.
fn transitions(w: &mut String, rows: &[Row], fig: &Path) -> Result<(), ReportError> {
    let _ = writeln!(
        w,
        "## UAV quit and join: transition gain\n\nThe window runs from two epochs before the earlier of the two runs' lineup changes (passive's and the controller's) to the later of their settling epochs, so a controller that delays a quit by flying is charged for its own transition too. The gain is (SC − SC_passive) / SC_passive over that window. The bound is the gain of a controller that held the static optimum of the UAVs serving before the change until the (later) change and that of the UAVs serving after it from then on. *change at* is the epoch of the lineup change in the passive run and in the policy's.\n\n| scenario | window (policy) | planner gain | sweeping planner gain | policy gain | bound | policy / bound | paper | change at (passive / policy) |\n|---|---|---|---|---|---|---|---|---|"
    );
    let pct =
        |g: Option<TransitionGain>| g.map_or("—".into(), |g| format!("{:+.2}%", 100.0 * g.gain));
    let changing: Vec<&Row> = rows
        .iter()
        .filter(|r| matches!(r.entry.kind, Kind::Quit | Kind::Join))
        .collect();
    for r in &changing {
        let beta = r.scenario.config.params.beta;
        let (before, after) = r.optima_around_change();
        let pol = r.policy.as_ref().and_then(|(_, ep)| r.gain(ep));
        let reference = pol.or_else(|| r.gain(&r.planner));
        let bound = reference.map(|g| g.bound(before, after, beta));
        let first = |c: &[u32]| c.first().map_or("—".into(), |t| t.to_string());
        let _ = writeln!(
            w,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} / {} |",
            r.entry.name,
            pol.map_or("—".into(), |g| format!("{}..{}", g.from, g.to)),
            pct(r.gain(&r.planner)),
            pct(r.gain(&r.sweeper)),
            pct(pol),
            bound.map_or("—".into(), |b| format!("{:+.2}%", 100.0 * b)),
            match (pol, bound) {
                (Some(g), Some(b)) if b > 0.0 => format!("{:.1}%", 100.0 * g.gain / b),
                _ => "—".into(),
            },
            r.entry.paper,
            first(&r.passive.changes),
            r.policy
                .as_ref()
                .map_or("—".into(), |(_, ep)| first(&ep.changes)),
        );
        let mut series = vec![
            served_series("passive", &r.passive.served),
            served_series("planner", &r.planner.served),
        ];
        if r.entry.kind == Kind::Quit {
            series.push(served_series("sweeping planner", &r.sweeper.served));
        }
        if let Some((_, ep)) = &r.policy {
            series.push(served_series("policy", &ep.served));
        }
        plot::lines(
            &fig.join(format!("served-{}.svg", r.entry.name)),
            &format!("{}: served users per epoch", r.entry.name),
            "epoch",
            "served users",
            &series,
        )?;
    }
    let _ = writeln!(
        w,
        "\nWith these users passive reaction recovers from a join within 2–3 epochs, so the paper's ≥ +10% for a join is out of reach for N = 4, 5 here: the bound says by how much.\n"
    );
    for r in &changing {
        let _ = writeln!(w, "![{0}](fig/served-{0}.svg)\n", r.entry.name);
    }
    Ok(())
}

/// Section 3. Static scenarios: where each controller settles against the optimum.
fn static_optimum_table(w: &mut String, rows: &[Row]) {
    let _ = writeln!(
        w,
        "## Maximum number of served users (paper Table 2)\n\n| N | paper | static optimum (search) | passive (settled) | policy (settled) | policy / optimum |\n|---|---|---|---|---|---|"
    );
    for (n, paper) in PAPER_STATIC {
        let Some(r) = rows.iter().find(|r| r.entry.name == format!("static-n{n}")) else {
            continue;
        };
        let opt = r.static_optimum();
        let (pol, ratio) = r
            .policy
            .as_ref()
            .map_or(("—".into(), "—".into()), |(_, ep)| {
                let s = settled_level(&ep.served);
                (format!("{s:.1}"), format!("{:.1}%", 100.0 * s / opt as f64))
            });
        let _ = writeln!(
            w,
            "| {n} | {paper} | {opt} | {:.1} | {pol} | {ratio} |",
            settled_level(&r.passive.served)
        );
    }
    let _ = writeln!(w);
}
