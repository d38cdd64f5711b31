//! The section "The paper's learner": our DDPG and TD3 against CleanRL's on
//! Pendulum-v1 (`results/pendulum/`), and the paper's recipe run as the
//! paper ran it (`results/paper/`): its convergence curves, Table 2 by
//! learning, the quit and join gains, one update per step against four,
//! and the recipe with one change at a time.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::plot::{self, Series};
use super::{PAPER_STATIC, ReportError, Row, mean_sd, read_csv};
use crate::heldout::mean_ci;
use crate::policy::Policy;

mod one_change;
mod paper_run;
mod pendulum;
mod updates;

use one_change::one_change;
use paper_run::{PaperRun, hyper, paper_runs, why_stopped};
use pendulum::pendulum;
use updates::updates_per_step;

/// The runs `DIR/PREFIX-sSEED.EXT`, by seed.
fn runs(dir: &Path, prefix: &str, ext: &str) -> Vec<(u64, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<(u64, PathBuf)> = entries
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let seed = name
                .strip_prefix(&format!("{prefix}-s"))?
                .strip_suffix(ext)?
                .parse()
                .ok()?;
            Some((seed, e.path()))
        })
        .collect();
    out.sort();
    out
}

/// The band drawn around a mean over seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Band {
    /// The 95% t-interval of the mean.
    Ci95,
    /// The lowest and highest seed.
    Range,
}

/// Per index, the mean over `curves` (those long enough) and its band.
fn banded(label: &str, curves: &[Vec<(f64, f64)>], band: Band) -> Series {
    let len = curves.iter().map(Vec::len).min().unwrap_or(0);
    let mut s = Series {
        label: label.into(),
        points: Vec::new(),
        band: Vec::new(),
    };
    for i in 0..len {
        let x = curves[0][i].0;
        let ys: Vec<f64> = curves.iter().map(|c| c[i].1).collect();
        let (m, h) = mean_ci(&ys);
        s.points.push((x, m));
        if curves.len() > 1 {
            let (lo, hi) = match band {
                Band::Ci95 => (m - h, m + h),
                Band::Range => (
                    ys.iter().copied().fold(f64::INFINITY, f64::min),
                    ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                ),
            };
            s.band.push((x, lo, hi));
        }
    }
    s
}

/// An exploration variance for a table: three decimals, or in scientific
/// notation below 0.001 (where three decimals would read as no noise).
fn variance(v: f64) -> String {
    if v >= 0.001 {
        format!("{v:.3}")
    } else {
        format!("{v:.1e}")
    }
}

/// The scenarios the paper's recipe is run on, in the paper's order.
const PAPER_RUNS: [&str; 7] = [
    "static-n3",
    "static-n4",
    "static-n5",
    "static-n6",
    "quit-n5",
    "join-n4",
    "dyn-n5",
];

/// The paper's recipe: per run, per scenario's curves, Table 2 by learning.
fn recipe(w: &mut String, rows: &[Row], out: &Path, fig: &Path) -> Result<(), ReportError> {
    let dir = out.join("paper");
    let row = |name: &str| rows.iter().find(|r| r.entry.name == name);
    let mut all: Vec<RecipeRuns<'_>> = Vec::new();
    for s in PAPER_RUNS {
        let rs = paper_runs(&dir, s);
        if let Some(r) = row(s).filter(|_| !rs.is_empty()) {
            all.push((s, r.sc(&r.passive), rs));
        }
    }
    if all.is_empty() {
        return Ok(());
    }
    recipe_table(w, &all);
    recipe_figures(w, &all, fig)?;
    table2_by_learning(w, &all, rows);
    recipe_gains(w, &all);
    if let Some(r) = row("static-n5") {
        updates_per_step(w, out, r.sc(&r.passive));
    }
    one_change(w, out, &PAPER_RUNS, &|s| row(s).map(|r| r.sc(&r.passive)));
    Ok(())
}

/// A scenario's paper-recipe runs, with passive reaction's episode score
/// on its file.
type RecipeRuns<'a> = (&'a str, f64, Vec<PaperRun>);

/// The recipe's settings and one row per run: how far it got and what it
/// settled at.
fn recipe_table(w: &mut String, all: &[RecipeRuns<'_>]) {
    let _ = writeln!(
        w,
        "### The paper's recipe (PSR-APC)\n\n`uavreg train --paper`: the blind state, polar actions, 400-300 ReLU/tanh, actor and critic lr 1e-4 with L2 1e-4, batch 512, τ = 0.001, γ = 0.9, exploration variance 0.6 decaying ×0.9995 per episode, the terminate edge rule, one update per collected step, and the APC host with one worker per core (2 here), for at most 10,000 episodes or until the greedy score stops improving: `--set patience=200` ends a run after 200 greedy tests in a row (2,000 episodes) without a better one, our reading of \"or until the moving average stops improving\", taken on the greedy score (the training episode's moving average is too noisy to say when it stops). The seed-1 runs were started without it and given it on resuming (it only says where a run stops; the counter of tests without a better one is in the checkpoint). The paper says the noise decays \"over time steps\"; per 100-step episode ×0.9995 a step would leave no noise after about 140 of its 10,000 episodes, so we read it per episode, which leaves σ² = 0.6·0.9995^10000 ≈ 0.004 at the end. The runs' files are in `results/paper/` (per-episode log; sidecar and weights once a run has finished, each sidecar giving its command). A run still going is shown as far as it got: they take hours here and resume from their checkpoints (`train --resume`) across sessions. *best test* is the best greedy test episode (one every 10 episodes) so far, as a share of passive reaction's episode score, and *best at* the episode it came at, with the exploration variance then; *σ² at the end* the exploration variance of the last episode logged (the paper's schedule reaches 0.004 only at episode 10,000); *settled* the served count the chosen agent settles at; the wall time is the run's elapsed time on the shared 2-core machine (mostly beside another run), not counting the time between a stop and its resume.\n\n| scenario | seed | episodes | σ² at the end | updates | wall time | best test / passive | best at (σ²) | settled | optimum | state |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for (s, passive, rs) in all {
        for r in rs {
            let best = r.best_test();
            let (episodes, updates, wall) = r.logged;
            let (settled, optimum, state) = match &r.policy {
                Some(p) => (
                    format!("{:.1}", p.meta.evaluation.settled_served),
                    p.meta.evaluation.optimum.to_string(),
                    why_stopped(p),
                ),
                None => (
                    "—".into(),
                    "—".into(),
                    format!("running ({episodes} of 10,000)"),
                ),
            };
            let _ = writeln!(
                w,
                "| {s} | {} | {episodes} | {} | {updates} | {:.1} h | {:.1}% | {} | {settled} | {optimum} | {state} |",
                r.seed,
                variance(r.noise_end),
                wall / 3600.0,
                100.0 * best / passive,
                r.best_at()
                    .map_or("—".into(), |(e, v)| format!("{e:.0} ({})", variance(v))),
            );
        }
    }
    let _ = writeln!(w);
    noise_left(w, all.iter().flat_map(|(_, _, rs)| rs));
}

/// A line on how much exploration the finished runs still had when they
/// stopped, against what the paper's whole budget leaves.
fn noise_left<'a>(w: &mut String, runs: impl Iterator<Item = &'a PaperRun>) {
    let ends: Vec<f64> = runs
        .filter(|r| r.policy.is_some())
        .map(|r| r.noise_end)
        .collect();
    let lo = ends.iter().copied().reduce(f64::min);
    let hi = ends.iter().copied().reduce(f64::max);
    if let (Some(lo), Some(hi)) = (lo, hi) {
        // What the paper's schedule leaves after its whole budget.
        let c = crate::learn::config::TrainConfig::paper();
        let paper = c.noise_variance * c.noise_decay.powi(c.episodes as i32);
        let _ = writeln!(
            w,
            "The finished runs stopped with an exploration variance of σ² = {lo:.3} to {hi:.3}, {:.0} to {:.0} times the {paper:.3} the paper's 10,000 episodes end with: each stopped by the patience rule or its time budget long before its noise was as small as the end of the paper's schedule.\n",
            lo / paper,
            hi / paper,
        );
    }
}

/// Per scenario, the greedy test score over training, as a share of
/// passive reaction's (a 95% band over several seeds).
fn recipe_figures(w: &mut String, all: &[RecipeRuns<'_>], fig: &Path) -> Result<(), ReportError> {
    for (s, passive, rs) in all {
        let share = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
            v.iter().map(|&(e, y)| (e, 100.0 * y / passive)).collect()
        };
        let tests: Vec<Vec<(f64, f64)>> = rs.iter().map(|r| share(&r.tests)).collect();
        let name = format!("paper-{s}.svg");
        plot::lines(
            &fig.join(&name),
            &format!(
                "{s}, paper's recipe: greedy test score over training ({} seed{})",
                rs.len(),
                if rs.len() == 1 {
                    ""
                } else {
                    "s, mean and 95% band"
                }
            ),
            "episode",
            "greedy test SC / passive (%)",
            &[banded("greedy test", &tests, Band::Ci95)],
        )?;
        let _ = writeln!(w, "![{s}: paper's recipe](fig/{name})\n");
    }
    Ok(())
}

/// The paper's Table 2 beside our optimum and the settled served count of
/// each finished static run.
fn table2_by_learning(w: &mut String, all: &[RecipeRuns<'_>], rows: &[Row]) {
    let row = |name: &str| rows.iter().find(|r| r.entry.name == name);
    let _ = writeln!(
        w,
        "The paper's convergence figures (its \"Convergence with 95% credit interval\" for N = 3..6 without dynamics, and for the quit and join cases) show the accumulated US score of the episode, smoothed over the latest 100 episodes, rising and settling in a narrow range within its 10,000 episodes, later for more UAVs. Ours show the greedy test episode's score instead of the noisy training episode's, so that a curve means what the policy would do.\n\n**Table 2 by learning.** The settled served count of each learned static policy (finished runs), beside the paper's and our optimum. The paper's 56/71/80/88 are what its learned agents served; our σ (the hot spots' spread, docs/model.md) was calibrated so that our *optimum* reproduces them (57/73/81/87), not to what a learner reaches.\n\n| N | paper (learned) | our optimum | paper's recipe here (settled: mean over finished seeds, ± its 95% interval) |\n|---|---|---|---|"
    );
    for (n, paper) in PAPER_STATIC {
        let name = format!("static-n{n}");
        let finished: Vec<&Policy> = all
            .iter()
            .filter(|(s, _, _)| *s == name)
            .flat_map(|(_, _, rs)| rs.iter().filter_map(|r| r.policy.as_ref()))
            .collect();
        let Some(optimum) = row(&name).map(Row::static_optimum) else {
            continue;
        };
        let here = if finished.is_empty() {
            let running = all.iter().any(|(s, _, _)| *s == name);
            (if running { "running" } else { "not run yet" }).to_string()
        } else {
            let settled: Vec<f64> = finished
                .iter()
                .map(|p| p.meta.evaluation.settled_served)
                .collect();
            let timed = finished
                .iter()
                .filter(|p| why_stopped(p).starts_with("stopped"))
                .count();
            settled_cell(&settled, timed)
        };
        let _ = writeln!(w, "| {n} | {paper} | {optimum} | {here} |");
    }
    let _ = writeln!(w);
}

/// Table 2's cell for the learned served counts `settled` of a scenario's
/// finished runs, `timed` of them stopped by their time budget: the mean,
/// with two or more its 95% interval, and how many seeds it is over.
fn settled_cell(settled: &[f64], timed: usize) -> String {
    let (m, half) = mean_ci(settled);
    let band = if settled.len() > 1 {
        format!(" ± {half:.1}")
    } else {
        String::new()
    };
    format!(
        "{m:.1}{band} ({} seed{}{})",
        settled.len(),
        if settled.len() == 1 { "" } else { "s" },
        if timed == 0 {
            String::new()
        } else {
            format!(", {timed} stopped by its time budget")
        }
    )
}

/// The transition gain of the finished quit and join runs.
fn recipe_gains(w: &mut String, all: &[RecipeRuns<'_>]) {
    let gains: Vec<String> = all
        .iter()
        .filter(|(s, _, _)| s.starts_with("quit") || s.starts_with("join"))
        .flat_map(|(s, _, rs)| {
            rs.iter().filter_map(move |r| {
                let g = r.policy.as_ref()?.meta.evaluation.gain;
                Some(format!(
                    "| {s} | {} | {} |",
                    r.seed,
                    g.map_or("—".into(), |g| format!("{:+.2}%", 100.0 * g))
                ))
            })
        })
        .collect();
    if !gains.is_empty() {
        let _ = writeln!(
            w,
            "**Quit and join.** The transition gain of the finished paper-recipe policies over passive reaction (measured as in \"UAV quit and join\" above, whose *paper* column gives the paper's).\n\n| scenario | seed | transition gain |\n|---|---|---|\n{}\n",
            gains.join("\n")
        );
    }
}

/// The section.
pub fn section(w: &mut String, rows: &[Row], out: &Path, fig: &Path) -> Result<(), ReportError> {
    let before = w.len();
    let _ = writeln!(w, "## The paper's learner\n");
    let head = w.len();
    pendulum(w, out, fig)?;
    recipe(w, rows, out, fig)?;
    if w.len() == head {
        w.truncate(before);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writes a Pendulum run whose 75 episodes all return `r`.
    fn run(dir: &Path, name: &str, r: f64) {
        let rows: String = (0..75)
            .map(|k| format!("{},{r}\n", 200 * k + 199))
            .collect();
        std::fs::write(
            dir.join(name),
            format!("global_step,episodic_return\n{rows}"),
        )
        .unwrap();
    }

    #[test]
    fn the_noise_left_is_read_from_the_finished_runs_only() {
        let side = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper/static-n5-s1.toml");
        let run = |noise_end: f64, finished: bool| PaperRun {
            seed: 1,
            policy: finished.then(|| Policy::load(&side).unwrap()),
            tests: Vec::new(),
            tested_updates: Vec::new(),
            tested_noise: Vec::new(),
            logged: (1, 1, 1.0),
            noise_end,
        };
        let runs = [run(0.2, true), run(0.04, true), run(0.001, false)];
        let mut w = String::new();
        noise_left(&mut w, runs.iter());
        assert_eq!(
            (variance(0.0392), variance(3.1e-5)),
            ("0.039".into(), "3.1e-5".into())
        );
        assert!(
            w.contains("σ² = 0.040 to 0.200, 10 to 50 times the 0.004"),
            "{w}"
        );
        let mut w = String::new();
        noise_left(&mut w, runs[2..].iter());
        assert!(w.is_empty(), "nothing finished: {w}");
    }

    #[test]
    fn table_2s_cell_gives_the_interval_only_over_several_seeds() {
        assert_eq!(
            settled_cell(&[51.2], 1),
            "51.2 (1 seed, 1 stopped by its time budget)"
        );
        // Mean 45.0, sd 6.0: t(2) = 4.303, half-width 4.303·6/√3 = 14.9.
        assert_eq!(
            settled_cell(&[51.0, 45.0, 39.0], 0),
            "45.0 ± 14.9 (3 seeds)"
        );
    }

    #[test]
    fn the_pendulum_verdict_follows_cleanrls_band() {
        let out = tempfile::tempdir().unwrap();
        let fig = out.path().join("fig");
        std::fs::create_dir_all(&fig).unwrap();
        let dir = out.path().join("pendulum");
        std::fs::create_dir_all(&dir).unwrap();
        // CleanRL: −150, −200, −250 (sd 50). Ours: DDPG at −190 (inside),
        // TD3 at −300 (outside).
        for (s, r) in [(1, -150.0), (2, -200.0), (3, -250.0)] {
            run(&dir, &format!("cleanrl-ddpg-s{s}.csv"), r);
            run(&dir, &format!("cleanrl-td3-s{s}.csv"), r);
            run(&dir, &format!("ours-ddpg-s{s}.csv"), -190.0);
            run(&dir, &format!("ours-td3-s{s}.csv"), -300.0);
        }
        let mut w = String::new();
        pendulum(&mut w, out.path(), &fig).unwrap();
        let row = |algo: &str| {
            w.lines()
                .find(|l| l.starts_with(&format!("| {algo} | ours |")))
                .unwrap()
                .to_string()
        };
        assert!(row("DDPG").contains("| yes (+10.0"), "{w}");
        assert!(row("TD3").contains("**no** (-100.0"), "{w}");
        assert!(
            w.contains("| DDPG | cleanrl | 3 | 15000 | -200.0 ± 50.0 |"),
            "{w}"
        );
        assert!(fig.join("pendulum-td3.svg").exists());
        // No runs: no section.
        let mut none = String::new();
        section(&mut none, &[], &out.path().join("nothing"), &fig).unwrap();
        assert!(none.is_empty());
    }
}

/// The episode logs the sections' tests write.
#[cfg(test)]
mod test_log;
