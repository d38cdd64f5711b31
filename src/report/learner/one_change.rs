//! "One change at a time": the paper's recipe with a single setting changed,
//! at the paper's budget (`bringup/paper-ablation.sh`,
//! `results/paper/ablation/VARIANT/`), beside the unchanged recipe's run of
//! the same scenario and seed: which change, alone, gets the recipe to the
//! static optimum. Changes made together (a directory named `warm+cartesian`)
//! follow the single ones: the smallest set that gets there when no single
//! change does.

use std::fmt::Write as _;
use std::path::Path;

use super::{PaperRun, paper_runs, why_stopped};

/// The variants, in the order of the page, with what each changes.
pub(super) const VARIANTS: [(&str, &str); 6] = [
    ("cartesian", "cartesian actions instead of polar"),
    ("small", "a 128-128 network instead of 400-300"),
    ("td3", "TD3 instead of DDPG"),
    ("warm", "a warm start: the actor cloned from planner:1"),
    ("shorten", "the shorten edge rule instead of terminate"),
    (
        "critic",
        "a critic warm-up: the actor held for the first 5,000 updates while the critic learns",
    ),
];

/// The runs made with several changes together: the directories of `dir`
/// whose names join known variants with `+`, in name order, each with its
/// label for the page (`warm + cartesian`).
fn combined(dir: &Path) -> Vec<(String, String)> {
    let known = |part: &str| VARIANTS.iter().any(|(v, _)| *v == part);
    let mut found: Vec<(String, String)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|name| name.contains('+') && name.split('+').all(known))
        .map(|name| (name.replace('+', " + "), name))
        .collect();
    found.sort();
    found
}

/// One row: how far the run got; as shares of `passive`, its first greedy
/// test (what the first updates made of the start), its best test and the
/// agent it chose; what that agent settled at against the optimum; and why
/// it stopped.
fn row(w: &mut String, label: &str, scenario: &str, r: &PaperRun, passive: f64) {
    let share = |sc: f64| format!("{:.1}%", 100.0 * sc / passive);
    let first = r.tests.first().map_or("—".into(), |t| share(t.1));
    let best = share(r.best_test());
    let (episodes, _, wall) = r.logged;
    let (chosen, settled, state) = match &r.policy {
        Some(p) => {
            let e = &p.meta.evaluation;
            (
                share(e.score),
                format!("{:.1} of {}", e.settled_served, e.optimum),
                why_stopped(p),
            )
        }
        None => (
            "—".into(),
            "—".into(),
            format!("running ({episodes} of 10,000)"),
        ),
    };
    let _ = writeln!(
        w,
        "| {label} | {scenario} | {} | {episodes} | {:.1} h | {first} | {best} | {chosen} | {settled} | {state} |",
        r.seed,
        wall / 3600.0,
    );
}

/// The table, when `out/paper/ablation/` holds a run of any variant;
/// `passive` gives passive reaction's SC on a scenario's file.
pub(super) fn one_change(
    w: &mut String,
    out: &Path,
    scenarios: &[&str],
    passive: &dyn Fn(&str) -> Option<f64>,
) {
    let dir = out.join("paper/ablation");
    let mut lines = String::new();
    for &s in scenarios {
        let Some(p) = passive(s) else { continue };
        let mut any = false;
        let mut block = String::new();
        let singles = VARIANTS.iter().map(|(v, _)| (v.to_string(), v.to_string()));
        for (label, name) in singles.chain(combined(&dir)) {
            for r in paper_runs(&dir.join(&name), s) {
                row(&mut block, &label, s, &r, p);
                any = true;
            }
        }
        if any {
            for r in paper_runs(&out.join("paper"), s) {
                row(&mut lines, "none (the paper's recipe)", s, &r, p);
            }
            lines.push_str(&block);
        }
    }
    if lines.is_empty() {
        return;
    }
    let changes: Vec<String> = VARIANTS
        .iter()
        .map(|(v, what)| format!("*{v}*: {what}"))
        .collect();
    let _ = writeln!(
        w,
        "**One change at a time, at the paper's budget.** The paper's recipe with a single setting changed (`bringup/paper-ablation.sh VARIANT SCENARIO SEED [MINUTES]`, `results/paper/ablation/VARIANT/`), up to 10,000 episodes or 200 greedy tests without a better one (or the wall-time budget its state names, so that it ends within one session), beside the unchanged recipe's run: {}. Changes joined by + were made together, after the single ones. Columns as in the recipe's table above: *first test* is the actor's first greedy test (after 10 episodes: with a warm start, what the first updates made of the clone), *best test* the best greedy test of the actor in training, *chosen* the episode score of the agent the run kept and *settled* its served count, against the static optimum; with a warm start the chosen agent can be the clone, which no tested actor beat.\n\n| change | scenario | seed | episodes | wall time | first test / passive | best test / passive | chosen / passive | settled | state |\n|---|---|---|---|---|---|---|---|---|---|\n{lines}",
        changes.join("; ")
    );
}

#[cfg(test)]
mod tests {
    use super::super::test_log::write_log;
    use super::*;

    /// A log of `n` episodes, one update and 36 s each.
    fn log(path: &Path, n: u64, score: impl Fn(u64) -> f64) {
        write_log(path, n, 1, 36, score);
    }

    #[test]
    fn a_variant_is_shown_beside_the_unchanged_recipe_once_it_has_a_run() {
        let out = tempfile::tempdir().unwrap();
        let passive = |s: &str| (s == "static-n5").then_some(1000.0);
        log(&out.path().join("paper/static-n5-s1.log.csv"), 500, |e| {
            e as f64
        });
        let mut w = String::new();
        one_change(&mut w, out.path(), &["static-n5"], &passive);
        assert!(w.is_empty(), "no variant run: no table");
        log(
            &out.path().join("paper/ablation/warm/static-n5-s1.log.csv"),
            200,
            |e| (900 + e) as f64,
        );
        // A run of a scenario with no passive score is left out.
        log(
            &out.path().join("paper/ablation/td3/quit-n5-s1.log.csv"),
            100,
            |e| e as f64,
        );
        one_change(&mut w, out.path(), &["static-n5", "quit-n5"], &passive);
        assert!(
            w.contains("| none (the paper's recipe) | static-n5 | 1 | 500 | 5.0 h | 1.0% | 50.0% | — | — | running (500 of 10,000) |"),
            "{w}"
        );
        assert!(
            w.contains(
                "| warm | static-n5 | 1 | 200 | 2.0 h | 91.0% | 110.0% | — | — | running (200 of 10,000) |"
            ),
            "{w}"
        );
        assert!(!w.contains("quit-n5"), "{w}");
    }

    #[test]
    fn changes_made_together_follow_the_single_ones_and_unknown_names_are_left_out() {
        let out = tempfile::tempdir().unwrap();
        let passive = |_: &str| Some(1000.0);
        let ablation = out.path().join("paper/ablation");
        log(&ablation.join("warm/static-n5-s1.log.csv"), 100, |_| 500.0);
        log(
            &ablation.join("warm+cartesian/static-n5-s1.log.csv"),
            100,
            |_| 990.0,
        );
        log(
            &ablation.join("warm+bogus/static-n5-s1.log.csv"),
            100,
            |_| 1.0,
        );
        let mut w = String::new();
        one_change(&mut w, out.path(), &["static-n5"], &passive);
        let single = w.find("| warm | static-n5 |").expect(&w);
        let together = w
            .find("| warm + cartesian | static-n5 | 1 | 100 | 1.0 h | 99.0% | 99.0% | — |")
            .expect(&w);
        assert!(single < together, "{w}");
        assert!(!w.contains("bogus"), "{w}");
    }
}
