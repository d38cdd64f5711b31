//! The results page's first section: each shipped policy on held-out days
//! of its family, with and without the runtime guard, from
//! `results/heldout/NAME.json` (written by `bringup/heldout.sh`, i.e.
//! `uavreg eval --draws N --guard --json`). The summaries are recomputed
//! here from the JSON's per-day rows, not copied from its summary.

use std::fmt::Write as _;
use std::path::Path;

use serde::Deserialize;

use super::ReportError;
use super::plot::{Series, lines};
use crate::heldout::{DrawRow, Summary, summarise};
use crate::scenario::{CHAINS, Kind, TABLE};

/// `eval --draws --json` as the page reads it.
#[derive(Debug, Clone, Deserialize)]
pub struct HeldOut {
    /// Scenario name.
    pub scenario: String,
    /// First draw seed.
    pub seed: u64,
    /// Days scored.
    pub draws: u64,
    /// The controllers: those under test (the policy and the guarded
    /// policy, for a family's file), then passive and planner:1.
    pub controllers: Vec<String>,
    /// One row per day.
    pub rows: Vec<Row>,
}

/// One day as the JSON has it.
#[derive(Debug, Clone, Deserialize)]
pub struct Row {
    /// Draw seed.
    pub draw: u64,
    /// The policy's and the guarded policy's SC.
    pub scores: Vec<f64>,
    /// Passive reaction's SC.
    pub passive: f64,
    /// planner:1's SC.
    pub planner: f64,
    /// Whether each tested run left the area.
    pub terminated: Vec<bool>,
    /// Take-overs by passive reaction, per tested run.
    pub takeovers: Vec<usize>,
}

impl HeldOut {
    /// Reads `path`, a policy and its guarded run; `None` when it is
    /// absent or not this format.
    pub fn read(path: &Path) -> Option<Self> {
        Self::read_any(path).filter(|h| h.rows.iter().all(|r| r.scores.len() == 2))
    }

    /// Reads `path` with any number of controllers under test (`eval
    /// --with`); `None` when it is absent, not this format, or a row's
    /// scores do not match the controllers.
    pub fn read_any(path: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(path).ok()?;
        let h: Self = serde_json::from_str(&text).ok()?;
        let tested = h.controllers.len().checked_sub(2)?;
        (h.rows.iter().all(|r| r.scores.len() == tested)).then_some(h)
    }

    /// The rows as [`DrawRow`]s.
    pub fn draw_rows(&self) -> Vec<DrawRow> {
        self.rows
            .iter()
            .map(|r| DrawRow {
                draw: r.draw,
                scores: r.scores.clone(),
                passive: r.passive,
                planner: r.planner,
                terminated: r.terminated.clone(),
                takeovers: r.takeovers.clone(),
            })
            .collect()
    }
}

/// The targets for a family of `kind`, as one verdict: (mean vs
/// passive, mean vs planner, share ≥ passive, worst unguarded, worst guarded).
pub fn targets(kind: Kind) -> (f64, Option<f64>, Option<f64>, f64, f64) {
    match kind {
        Kind::Static => (0.99, None, None, 0.95, 0.99),
        _ => (1.0, Some(0.99), Some(0.7), 0.95, 0.99),
    }
}

/// Whether the figures of one family meet its targets.
pub fn met(kind: Kind, plain: &(Summary, Summary), guarded: &(Summary, Summary)) -> bool {
    let (mean_p, mean_q, share, worst, worst_g) = targets(kind);
    let ok = |s: &(Summary, Summary)| {
        s.0.mean >= mean_p
            && mean_q.is_none_or(|m| s.1.mean >= m)
            && share.is_none_or(|m| s.0.at_least_one >= m)
    };
    ok(plain) && plain.0.worst >= worst && guarded.0.worst >= worst_g
}

fn pct(s: &Summary) -> String {
    format!("{:.2}% ± {:.2}", 100.0 * s.mean, 100.0 * s.half_width)
}

/// One table line of a family: the policy's figures, plain or guarded.
pub fn line(name: &str, label: &str, s: &(Summary, Summary), worst_draw: u64) -> String {
    format!(
        "| {name} | {label} | {} | {} | {:.0}% | {:.2}% ({worst_draw}) |",
        pct(&s.0),
        pct(&s.1),
        100.0 * s.0.at_least_one,
        100.0 * s.0.worst
    )
}

/// Writes the section; families without a JSON file are listed as not run.
pub fn section(w: &mut String, results: &Path, fig: &Path) -> Result<(), ReportError> {
    let _ = writeln!(
        w,
        "## Held-out days (the primary measure)\n\nEach shipped policy on days of its scenario's family (docs/model.md, \"Families of days\") whose seeds its training never used: the users redrawn around the same hot spots, the starts moved, the low battery on another serving UAV, the joiner launched at another epoch. Passive reaction and planner:1 are run on every day. Per family: the mean of the day-by-day ratio of the policy's SC to passive's and to planner:1's with a 95% interval (Student's t), the share of days at or above passive, and the worst day (its draw seed). *guarded* is the same policy under the runtime guard (docs/model.md, \"The runtime guard\": margin 2 users, 2 epochs). From `results/heldout/NAME.json`, written by `bringup/heldout.sh`.\n\nTargets: for quit, join, dynamic and chain families a mean of at least 100% of passive and 99% of planner:1, at least 70% of days at or above passive, the worst day at least 95% of passive (99% guarded); for static families a mean of at least 99% of passive and the same worst days.\n\n| family | policy | / passive (95%) | / planner:1 (95%) | days ≥ passive | worst / passive (draw) |\n|---|---|---|---|---|---|"
    );
    let mut verdicts = Vec::new();
    let mut missing = Vec::new();
    let mut figures = Vec::new();
    for e in TABLE.iter().chain(&CHAINS) {
        let Some(h) = HeldOut::read(&results.join("heldout").join(format!("{}.json", e.name)))
        else {
            missing.push(e.name);
            continue;
        };
        let rows = h.draw_rows();
        let plain = summarise(&rows, 0);
        let guarded = summarise(&rows, 1);
        let draw_at = |s: &(Summary, Summary)| rows.get(s.0.worst_at).map_or(0, |r| r.draw);
        let _ = writeln!(w, "{}", line(e.name, "plain", &plain, draw_at(&plain)));
        let _ = writeln!(
            w,
            "{}",
            line(e.name, "guarded", &guarded, draw_at(&guarded))
        );
        let takeover_days = rows.iter().filter(|r| r.takeovers[1] > 0).count();
        verdicts.push((
            e.name,
            met(e.kind, &plain, &guarded),
            h.draws,
            h.seed,
            takeover_days,
        ));
        ratio_figure(&fig.join(format!("heldout-{}.svg", e.name)), e.name, &rows)?;
        figures.push(e.name);
    }
    let _ = writeln!(
        w,
        "\n| family | targets | days | first seed | days the guard took over |\n|---|---|---|---|---|"
    );
    for (name, ok, days, seed, takeovers) in &verdicts {
        let _ = writeln!(
            w,
            "| {name} | {} | {days} | {seed} | {takeovers} |",
            if *ok { "met" } else { "**missed**" }
        );
    }
    let n_met = verdicts.iter().filter(|v| v.1).count();
    let _ = writeln!(
        w,
        "\nTargets met in {n_met} of {} families.",
        verdicts.len()
    );
    if !missing.is_empty() {
        let _ = writeln!(
            w,
            "Not run yet (no `results/heldout/NAME.json`): {}.",
            missing.join(", ")
        );
    }
    let _ = writeln!(
        w,
        "\nThe distribution of policy / passive over the days, sorted, one figure per family:\n"
    );
    for name in figures {
        let _ = writeln!(w, "![{name}](fig/heldout-{name}.svg)\n");
    }
    Ok(())
}

/// The figure of a family's held-out days: the policy's and the guarded
/// policy's ratio to passive, each sorted over the days.
fn ratio_figure(file: &Path, name: &str, rows: &[DrawRow]) -> Result<(), ReportError> {
    let sorted = |k: usize| -> Vec<(f64, f64)> {
        let mut v: Vec<f64> = rows
            .iter()
            .map(|r| 100.0 * crate::heldout::ratio(r.scores[k], r.passive))
            .collect();
        v.sort_by(f64::total_cmp);
        let n = v.len().max(1) as f64;
        v.into_iter()
            .enumerate()
            .map(|(i, y)| (100.0 * (i as f64 + 0.5) / n, y))
            .collect()
    };
    let series = [
        Series {
            label: "policy".into(),
            points: sorted(0),
            band: Vec::new(),
        },
        Series {
            label: "policy, guarded".into(),
            points: sorted(1),
            band: Vec::new(),
        },
    ];
    lines(
        file,
        &format!("{name}: held-out days, policy / passive"),
        "share of days (%), sorted by the ratio",
        "SC / passive's SC (%)",
        &series,
    )?;
    Ok(())
}
