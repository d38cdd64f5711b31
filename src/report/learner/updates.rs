//! "Updates per step": the paper's recipe on static-n5 with one update per
//! collected step (`results/paper/`) and with four
//! (`results/paper/updates4/`), seed 1, compared at equal episodes. The
//! paper does not say how many it makes; this shows whether our choice of
//! one is what holds the recipe back.

use std::fmt::Write as _;
use std::path::Path;

use super::super::read_csv;

/// One logged episode of a paper-recipe run: (episode, updates, elapsed s,
/// greedy test SC if it had one).
type Logged = (u64, u64, f64, Option<f64>);

/// The episodes of the log at `path` (none if it is missing or unreadable).
fn logged(path: &Path) -> Vec<Logged> {
    let Some(rows) = read_csv(path) else {
        return Vec::new();
    };
    let num = |r: &Vec<String>, i: usize| r.get(i)?.parse::<f64>().ok();
    rows.iter()
        .filter_map(|r| Some((num(r, 0)? as u64, num(r, 7)? as u64, num(r, 8)?, num(r, 9))))
        .collect()
}

/// By episode `at`: the best greedy test so far, and the updates and
/// elapsed time of the last episode logged up to it.
fn by_episode(log: &[Logged], at: u64) -> Option<(f64, u64, f64)> {
    let upto: Vec<&Logged> = log.iter().filter(|e| e.0 <= at).collect();
    let last = upto.iter().max_by_key(|e| e.0)?;
    let best = upto
        .iter()
        .filter_map(|e| e.3)
        .fold(f64::NEG_INFINITY, f64::max);
    best.is_finite().then_some((best, last.1, last.2))
}

/// The episodes the two runs are compared at: fixed marks up to the
/// shorter run, and its last episode.
fn marks(last: u64) -> Vec<u64> {
    let mut m: Vec<u64> = [250, 500, 1000, 1500, 2000, 3000, 4000, 5000, 7500, 10_000]
        .into_iter()
        .filter(|&e| e < last)
        .collect();
    m.push(last);
    m
}

/// The table, when both static-n5 seed-1 logs are in `out/paper`;
/// `passive` is passive reaction's SC on static-n5's file.
pub(super) fn updates_per_step(w: &mut String, out: &Path, passive: f64) {
    let one = logged(&out.join("paper").join("static-n5-s1.log.csv"));
    let four = logged(&out.join("paper/updates4").join("static-n5-s1.log.csv"));
    let last = |l: &[Logged]| l.iter().map(|e| e.0).max();
    let (Some(a), Some(b)) = (last(&one), last(&four)) else {
        return;
    };
    let _ = writeln!(
        w,
        "**Updates per step.** The paper does not say how many gradient updates its host makes per collected step; ours makes one. static-n5, seed 1, the same recipe with four (`--set updates_per_step=4`, `results/paper/updates4/`), compared at equal episodes: the best greedy test so far as a share of passive reaction's SC, and the updates made by then. If four did much better per episode, the choice of one would be what holds the recipe back.\n\n| episode | 1 per step: best test / passive | updates | 4 per step: best test / passive | updates |\n|---|---|---|---|---|"
    );
    for at in marks(a.min(b)) {
        let (Some(x), Some(y)) = (by_episode(&one, at), by_episode(&four, at)) else {
            continue;
        };
        let _ = writeln!(
            w,
            "| {at} | {:.1}% | {} | {:.1}% | {} |",
            100.0 * x.0 / passive,
            x.1,
            100.0 * y.0 / passive,
            y.1
        );
    }
    // The longer run's best over all of it, for what the shorter did not get to.
    let best = |l: &[Logged]| {
        l.iter()
            .filter_map(|e| Some((e.3?, e.0)))
            .fold((f64::NEG_INFINITY, 0), |m, x| if x.0 > m.0 { x } else { m })
    };
    let ((b1, e1), (b4, e4)) = (best(&one), best(&four));
    let _ = writeln!(
        w,
        "\nOver each whole run: one per step {:.1}% at best (episode {e1} of {a}), four per step {:.1}% (episode {e4} of {b}).\n",
        100.0 * b1 / passive,
        100.0 * b4 / passive,
    );
}

#[cfg(test)]
mod tests {
    use super::super::test_log::write_log;
    use super::*;

    /// A log of `n` episodes, `k` updates and 1 s each.
    fn log(path: &Path, n: u64, k: u64, score: impl Fn(u64) -> f64) {
        write_log(path, n, k, 1, score);
    }

    #[test]
    fn the_runs_are_compared_at_equal_episodes_up_to_the_shorter_one() {
        let out = tempfile::tempdir().unwrap();
        let paper = out.path().join("paper");
        log(&paper.join("static-n5-s1.log.csv"), 1200, 10, |e| e as f64);
        let mut w = String::new();
        updates_per_step(&mut w, out.path(), 1000.0);
        assert!(w.is_empty(), "one run alone: no table");
        // Four per step: better early, then it stops improving at 300.
        log(&paper.join("updates4/static-n5-s1.log.csv"), 700, 40, |e| {
            (2 * e).min(600) as f64
        });
        updates_per_step(&mut w, out.path(), 1000.0);
        assert!(w.contains("| 250 | 25.0% | 2500 | 50.0% | 10000 |"), "{w}");
        assert!(w.contains("| 500 | 50.0% | 5000 | 60.0% | 20000 |"), "{w}");
        assert!(w.contains("| 700 | 70.0% | 7000 | 60.0% | 28000 |"), "{w}");
        assert!(!w.contains("| 1000 |"), "{w}");
        assert!(
            w.contains("one per step 120.0% at best (episode 1200 of 1200), four per step 60.0% (episode 300 of 700)"),
            "{w}"
        );
    }
}
