//! Held-out evaluation over a family of days (docs/model.md, "Families of
//! days, and held-out evaluation"): every controller is run on every drawn
//! day, passive reaction and the planner are recomputed for each, and the
//! ratios to them are summarised with a 95% interval of the mean, the share
//! of days at or above passive and the worst day.
//!
//! The days are scored on all cores (one day per worker at a time); each
//! worker builds its own controllers, so a controller need not be `Send`.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;

use crate::control::Controller;
use crate::env::Env;
use crate::episode::{Episode, run_episode};
use crate::measure::episode_score;
use crate::scenario::Scenario;

/// The first seed of the held-out days: evaluation draws seeds from here
/// on, training draws below it (the trainer refuses more).
pub const HELD_OUT_FIRST: u64 = 1_000_000;

/// The reference controllers every day is also scored with, in this order:
/// passive reaction (the paper's comparison) and the planner one epoch ahead.
pub const REFERENCES: [&str; 2] = ["passive", "planner:1"];

/// One drawn day: the score of each controller on it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DrawRow {
    /// The draw's seed.
    pub draw: u64,
    /// SC of each controller under test, in the order asked.
    pub scores: Vec<f64>,
    /// SC of passive reaction on the same day.
    pub passive: f64,
    /// SC of `planner:1` on the same day.
    pub planner: f64,
    /// Whether each controller's episode was terminated by a move out of the
    /// area.
    pub terminated: Vec<bool>,
    /// How many times passive reaction took over each controller (guarded
    /// ones; 0 for the others).
    pub takeovers: Vec<usize>,
}

/// Builds the controllers to test on one drawn day (called once per worker
/// and day; the day is given so that a policy can be checked against it).
pub type MakeControllers<'a> =
    dyn Fn(&Scenario) -> anyhow::Result<Vec<Box<dyn Controller>>> + Sync + 'a;

/// Scores the controllers `make` builds, and both references, on each day of
/// `scenario`'s family drawn from `seeds`, on `workers` threads (at least 1).
/// `on_day` is called after each day (for a progress bar). Rows come back in
/// the order of `seeds`.
pub fn score_draws(
    scenario: &Scenario,
    seeds: &[u64],
    workers: usize,
    make: &MakeControllers<'_>,
    on_day: &(dyn Fn() + Sync),
) -> anyhow::Result<Vec<DrawRow>> {
    let next = AtomicUsize::new(0);
    let rows: Mutex<Vec<Option<DrawRow>>> = Mutex::new(vec![None; seeds.len()]);
    let first_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..workers.max(1).min(seeds.len().max(1)) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= seeds.len() || first_error.lock().is_ok_and(|e| e.is_some()) {
                        return;
                    }
                    match score_day(scenario, seeds[k], make) {
                        Ok(row) => {
                            if let Ok(mut r) = rows.lock() {
                                r[k] = Some(row);
                            }
                            on_day();
                        }
                        Err(e) => {
                            if let Ok(mut f) = first_error.lock() {
                                f.get_or_insert(e);
                            }
                            return;
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e);
    }
    let rows = rows.into_inner().unwrap_or_default();
    Ok(rows.into_iter().flatten().collect())
}

/// One day: the drawn scenario, each controller's and each reference's SC.
fn score_day(
    scenario: &Scenario,
    seed: u64,
    make: &MakeControllers<'_>,
) -> anyhow::Result<DrawRow> {
    let day = scenario.drawn(seed)?;
    let mut tested = make(&day)?;
    let mut refs: Vec<Box<dyn Controller>> = REFERENCES
        .iter()
        .map(|r| {
            crate::control::model_based(r, Default::default()).map(|c| c as Box<dyn Controller>)
        })
        .collect::<Result<_, _>>()?;
    let mut env = Env::new(day.config.clone());
    let mut run = |c: &mut dyn Controller| -> Episode { run_episode(&mut env, c) };
    let p = &day.config.params;
    let sc = |ep: &Episode| episode_score(&ep.served, p.beta, p.horizon);
    let eps: Vec<Episode> = tested.iter_mut().map(|c| run(c.as_mut())).collect();
    let passive = sc(&run(refs[0].as_mut()));
    let planner = sc(&run(refs[1].as_mut()));
    Ok(DrawRow {
        draw: seed,
        scores: eps.iter().map(sc).collect(),
        passive,
        planner,
        terminated: eps.iter().map(|e| e.terminated_at.is_some()).collect(),
        takeovers: tested
            .iter()
            .map(|c| c.guard_switches().iter().filter(|s| s.to_passive).count())
            .collect(),
    })
}

/// A summary of ratios over the days: their mean with a 95% interval, the
/// share at or above 1 and the worst one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Days summarised.
    pub days: usize,
    /// Mean ratio.
    pub mean: f64,
    /// Half-width of the 95% interval of the mean (Student's t).
    pub half_width: f64,
    /// Share of days with a ratio of at least 1.
    pub at_least_one: f64,
    /// The smallest ratio.
    pub worst: f64,
    /// Index (into the rows) of the smallest ratio.
    pub worst_at: usize,
}

impl Summary {
    /// The summary of `ratios` (empty: all zero).
    pub fn of(ratios: &[f64]) -> Self {
        let n = ratios.len();
        if n == 0 {
            return Self {
                days: 0,
                mean: 0.0,
                half_width: 0.0,
                at_least_one: 0.0,
                worst: 0.0,
                worst_at: 0,
            };
        }
        let (mean, half_width) = mean_ci(ratios);
        let (worst_at, worst) = ratios
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        Self {
            days: n,
            mean,
            half_width,
            // A ratio within rounding of 1 counts as equal (the same moves).
            at_least_one: ratios.iter().filter(|&&r| r >= 1.0 - 1e-12).count() as f64 / n as f64,
            worst,
            worst_at,
        }
    }
}

/// The ratio of `score` to `reference` (a reference of 0: 1 if the score is
/// 0 too, else a large number).
pub fn ratio(score: f64, reference: f64) -> f64 {
    if reference > 0.0 {
        score / reference
    } else if score > 0.0 {
        f64::MAX
    } else {
        1.0
    }
}

/// Controller `k`'s summaries over `rows`: against passive, then against the
/// planner.
pub fn summarise(rows: &[DrawRow], k: usize) -> (Summary, Summary) {
    let vs = |f: &dyn Fn(&DrawRow) -> f64| -> Vec<f64> {
        rows.iter().map(|r| ratio(r.scores[k], f(r))).collect()
    };
    (
        Summary::of(&vs(&|r| r.passive)),
        Summary::of(&vs(&|r| r.planner)),
    )
}

/// The mean of `v` and, with two values or more, the half-width of its 95%
/// t-interval (0 with one; both 0 with none).
pub fn mean_ci(v: &[f64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (mean, t975(n - 1) * (var / n as f64).sqrt())
}

/// The 0.975 quantile of Student's t with `df` degrees of freedom (table to
/// 30, then the normal's 1.96; 0 for df = 0).
pub fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => 0.0,
        d if d <= 30 => T[d - 1],
        d if d <= 60 => 2.00,
        d if d <= 120 => 1.98,
        _ => 1.96,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_of_known_ratios() {
        let s = Summary::of(&[1.0, 0.9, 1.1, 1.2]);
        assert_eq!(s.days, 4);
        assert!((s.mean - 1.05).abs() < 1e-12);
        // sd = 0.1291, t(3) = 3.182: 3.182 * 0.1291 / 2.
        assert!((s.half_width - 3.182 * 0.129_099_444_873_580_57 / 2.0).abs() < 1e-9);
        assert_eq!(s.at_least_one, 0.75);
        assert_eq!((s.worst, s.worst_at), (0.9, 1));
        assert_eq!(Summary::of(&[]).days, 0);
        assert_eq!(Summary::of(&[0.5]).half_width, 0.0);
    }

    #[test]
    fn mean_ci_of_known_values() {
        let (m, h) = mean_ci(&[2.0, 4.0, 6.0]);
        // sd = 2, t(2) = 4.303: 4.303 * 2 / sqrt(3).
        assert!((m - 4.0).abs() < 1e-12);
        assert!((h - 4.303 * 2.0 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(mean_ci(&[7.0]), (7.0, 0.0));
        assert_eq!(mean_ci(&[]), (0.0, 0.0));
    }

    #[test]
    fn ratio_handles_zero() {
        assert_eq!(ratio(2.0, 4.0), 0.5);
        assert_eq!(ratio(0.0, 0.0), 1.0);
        assert!(ratio(1.0, 0.0) > 1e300);
    }
}
