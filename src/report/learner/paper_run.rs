//! A paper-recipe run read from its files under `results/paper/`: its
//! greedy tests from the episode log, how far it got, and, once it has
//! finished, its sidecar and why it stopped.

use std::path::Path;

use super::super::read_csv;
use super::runs;
use crate::policy::Policy;

/// One paper-recipe run: its greedy tests (episode, SC) with the updates
/// made and the exploration variance by each, the last episode logged
/// (episode, updates, elapsed s) and its exploration variance, and its
/// sidecar once it has finished.
pub(super) struct PaperRun {
    pub(super) seed: u64,
    pub(super) policy: Option<Policy>,
    pub(super) tests: Vec<(f64, f64)>,
    pub(super) tested_updates: Vec<u64>,
    pub(super) tested_noise: Vec<f64>,
    pub(super) logged: (u64, u64, f64),
    pub(super) noise_end: f64,
}

impl PaperRun {
    /// The best greedy test SC of the run so far.
    pub(super) fn best_test(&self) -> f64 {
        self.tests
            .iter()
            .map(|t| t.1)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Where the best greedy test came (its first occurrence): the episode
    /// and the exploration variance of that episode.
    pub(super) fn best_at(&self) -> Option<(f64, f64)> {
        let best = self.best_test();
        let i = self.tests.iter().position(|t| t.1 == best)?;
        Some((self.tests[i].0, self.tested_noise.get(i).copied()?))
    }
}

/// The paper-recipe runs of `scenario` in `dir`, finished or in progress
/// (a log without a sidecar yet).
pub(super) fn paper_runs(dir: &Path, scenario: &str) -> Vec<PaperRun> {
    runs(dir, scenario, ".log.csv")
        .into_iter()
        .filter_map(|(seed, log_path)| {
            let log = read_csv(&log_path)?;
            let num = |r: &Vec<String>, i: usize| r.get(i)?.parse::<f64>().ok();
            let tested: Vec<_> = log
                .iter()
                .filter_map(|r| Some(((num(r, 0)?, num(r, 9)?), num(r, 7)? as u64, num(r, 6)?)))
                .collect();
            let tests = tested.iter().map(|t| t.0).collect();
            let tested_updates = tested.iter().map(|t| t.1).collect();
            let tested_noise = tested.iter().map(|t| t.2).collect();
            let last = log.last()?;
            let logged = (num(last, 0)? as u64, num(last, 7)? as u64, num(last, 8)?);
            let noise_end = num(last, 6)?;
            let side = dir.join(format!("{scenario}-s{seed}.toml"));
            Some(PaperRun {
                seed,
                policy: Policy::load(&side).ok(),
                tests,
                tested_updates,
                tested_noise,
                logged,
                noise_end,
            })
        })
        .collect()
}

/// A numeric hyper-parameter of the run that made `p`, from its sidecar.
pub(super) fn hyper(p: &Policy, k: &str) -> Option<f64> {
    p.meta
        .training
        .hyperparameters
        .get(k)
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
}

/// Why a finished paper-recipe run stopped, from its sidecar: its episode
/// budget, its time budget (`max_minutes`), or `patience` greedy tests in
/// a row without a better one.
pub(super) fn why_stopped(p: &Policy) -> String {
    let t = &p.meta.training;
    let budget = hyper(p, "episodes").unwrap_or(f64::INFINITY);
    let minutes = hyper(p, "max_minutes").unwrap_or(f64::INFINITY);
    if t.episodes as f64 >= budget {
        format!("finished ({budget:.0} episodes)")
    } else if t.wall_time_s >= 60.0 * minutes - 5.0 {
        format!("stopped by its time budget ({minutes:.0} min)")
    } else {
        match hyper(p, "patience") {
            Some(n) => format!("finished ({n:.0} tests without a better one)"),
            None => "finished".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_test_is_placed_at_its_first_episode_with_the_noise_then() {
        let mut r = PaperRun {
            seed: 1,
            policy: None,
            tests: vec![(10.0, 5.0), (20.0, 9.0), (30.0, 9.0), (40.0, 2.0)],
            tested_updates: vec![1, 2, 3, 4],
            tested_noise: vec![0.5, 0.4, 0.3, 0.2],
            logged: (40, 4, 1.0),
            noise_end: 0.2,
        };
        assert_eq!(r.best_at(), Some((20.0, 0.4)));
        r.tests.clear();
        assert_eq!(r.best_at(), None, "no test yet");
    }
}
