//! `uavreg eval --draws N --seed S [--guard]`: held-out evaluation over N
//! days of a scenario's family ([`crate::heldout`]): one line per
//! controller (the one asked, with `--guard` the same under the guard too,
//! those of `--with`, then passive reaction and `planner:1`), or every
//! day's row with `--json`.

use std::io::Write;

use anyhow::Result;
use serde_json::json;

use super::eval::{Args, controller};
use crate::control::Controller;
use crate::control::guard::Guarded;
use crate::heldout::{DrawRow, Summary, score_draws, summarise};

/// Scores `n` days from `a.seed` and prints the summary.
pub fn run(a: &Args, n: u64, out: impl Write) -> Result<()> {
    let s = super::load(&a.scenario)?;
    let search = a.search.config();
    let seeds: Vec<u64> = (a.seed..a.seed.saturating_add(n)).collect();
    let bar = super::progress::bar(n, &format!("eval {} over {n} days", a.controller));
    let workers = std::thread::available_parallelism().map_or(1, |p| p.get());
    let spec = a.controller.clone();
    let others = a.with.clone();
    let guard = a.guard_config();
    let rows = score_draws(
        &s,
        &seeds,
        workers,
        &|day| {
            let mut v = vec![controller(&spec, search, day)?];
            if let Some(g) = guard {
                let c = controller(&spec, search, day)?;
                v.push(Box::new(Guarded::new(c, g)) as Box<dyn Controller>);
            }
            for o in &others {
                v.push(controller(o, search, day)?);
            }
            Ok(v)
        },
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    let (names, tested) = controller_names(a);
    let with_refs = with_references(&rows);
    let sums: Vec<(Summary, Summary)> =
        (0..names.len()).map(|k| summarise(&with_refs, k)).collect();
    let scored = Scored {
        names,
        tested,
        rows,
        with_refs,
        sums,
    };
    if a.json {
        write_json(out, a, s.name(), n, &scored)
    } else {
        write_text(out, a, s.name(), n, &scored)
    }
}

/// The days scored, per controller: the controllers tested first (then
/// passive and planner:1), each day's row with and without the
/// references, and each controller's summary over passive and planner:1.
struct Scored {
    names: Vec<String>,
    tested: usize,
    rows: Vec<DrawRow>,
    with_refs: Vec<DrawRow>,
    sums: Vec<(Summary, Summary)>,
}

/// The controllers' names in their columns' order, and how many were
/// tested (the rest are the references, passive and planner:1).
fn controller_names(a: &Args) -> (Vec<String>, usize) {
    let mut names = vec![a.controller.clone()];
    if a.guard {
        names.push(format!("{} (guarded)", a.controller));
    }
    names.extend(a.with.iter().cloned());
    let tested = names.len();
    names.extend(["passive".to_string(), "planner:1".to_string()]);
    (names, tested)
}

/// Each day's row with passive and planner:1 as two more controllers, so
/// that the references are summarised as controllers too.
fn with_references(rows: &[DrawRow]) -> Vec<DrawRow> {
    rows.iter()
        .map(|r| {
            let mut scores = r.scores.clone();
            scores.extend([r.passive, r.planner]);
            let mut terminated = r.terminated.clone();
            terminated.extend([false, false]);
            let mut takeovers = r.takeovers.clone();
            takeovers.extend([0, 0]);
            DrawRow {
                scores,
                terminated,
                takeovers,
                ..r.clone()
            }
        })
        .collect()
}

/// `--json`: the summary per controller and every day's row.
fn write_json(mut out: impl Write, a: &Args, scenario: &str, n: u64, d: &Scored) -> Result<()> {
    let (names, sums, rows, with_refs) = (&d.names, &d.sums, &d.rows, &d.with_refs);
    let o = json!({
        "scenario": scenario,
        "seed": a.seed,
        "draws": n,
        "controllers": names,
        "summary": names.iter().zip(sums).enumerate().map(|(k, (c, (p, q)))| json!({
            "controller": c,
            "mean_score": mean(with_refs.iter().map(|r| r.scores[k])),
            "vs_passive": p,
            "vs_planner": q,
            "worst_draw": rows.get(p.worst_at).map(|r| r.draw),
        })).collect::<Vec<_>>(),
        "rows": rows,
    });
    outln!(out, "{o}");
    Ok(())
}

/// The table: per controller its mean SC, its ratios to passive and
/// planner:1 with 95% intervals, its share of days at or above passive
/// and its worst day; then the guard's takeovers and the days a move left
/// the area.
fn write_text(mut out: impl Write, a: &Args, scenario: &str, n: u64, d: &Scored) -> Result<()> {
    let (names, sums, rows, with_refs) = (&d.names, &d.sums, &d.rows, &d.with_refs);
    outln!(
        out,
        "{} family, {n} days (draws {}..{}): ratio of each day's SC to passive's and planner:1's",
        scenario,
        a.seed,
        a.seed + n - 1
    );
    outln!(
        out,
        "{:<40} {:>10} {:>18} {:>18} {:>9} {:>18}",
        "controller",
        "mean SC",
        "/ passive (95%)",
        "/ planner:1 (95%)",
        "≥ passive",
        "worst (draw)"
    );
    for (k, (c, (p, q))) in names.iter().zip(sums).enumerate() {
        let worst_draw = rows.get(p.worst_at).map_or(0, |r| r.draw);
        outln!(
            out,
            "{:<40} {:>10.0} {:>9.2}% ±{:>5.2} {:>9.2}% ±{:>5.2} {:>8.0}% {:>8.2}% ({})",
            c,
            mean(with_refs.iter().map(|r| r.scores[k])),
            100.0 * p.mean,
            100.0 * p.half_width,
            100.0 * q.mean,
            100.0 * q.half_width,
            100.0 * p.at_least_one,
            100.0 * p.worst,
            worst_draw
        );
    }
    if a.guard {
        let days = rows.iter().filter(|r| r.takeovers[1] > 0).count();
        let total: usize = rows.iter().map(|r| r.takeovers[1]).sum();
        outln!(
            out,
            "the guard handed {total} times to passive reaction, on {days} of {n} days"
        );
    }
    for (k, c) in names.iter().enumerate().take(d.tested) {
        let terminated = rows.iter().filter(|r| r.terminated[k]).count();
        if terminated > 0 {
            outln!(
                out,
                "{terminated} of {n} days of {c} ended by a move out of the area"
            );
        }
    }
    Ok(())
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { 0.0 } else { s / n as f64 }
}
