//! "One change at a time": the paper's recipe with a single setting changed,
//! at the paper's budget (`bringup/paper-ablation.sh`,
//! `results/paper/ablation/VARIANT/`), beside the unchanged recipe's run of
//! the same scenario and seed: which change, alone, gets the recipe to the
//! static optimum. Changes made together (a directory named `warm+cartesian`)
//! follow the single ones: the smallest set that gets there when no single
//! change does.

use std::fmt::Write as _;
use std::path::Path;

use super::{PaperRun, hyper, paper_runs, variance, why_stopped};
use crate::policy::Policy;

/// The variants, in the order of the page, with what each changes.
pub(super) const VARIANTS: [(&str, &str); 7] = [
    ("cartesian", "cartesian actions instead of polar"),
    ("small", "a 128-128 network instead of 400-300"),
    ("td3", "TD3 instead of DDPG"),
    ("warm", "a warm start: the actor cloned from planner:1"),
    ("shorten", "the shorten edge rule instead of terminate"),
    (
        "critic",
        "a critic warm-up: the actor held for the first 5,000 updates while the critic learns",
    ),
    (
        "decay",
        "the exploration variance decaying ×0.998 per episode instead of ×0.9995, so that the σ² of 0.004 the paper's schedule ends with at episode 10,000 is reached at 2,500",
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

/// A run's greedy tests (episode, SC) from the first after the actor's
/// first update on: past the critic warm-up that a finished run's sidecar
/// names (a running run's is taken as none). Before it, a warm-started
/// actor is still its clone.
fn trained_tests(r: &PaperRun) -> &[(f64, f64)] {
    let warmup = r.policy.as_ref().and_then(|p| hyper(p, "critic_warmup"));
    let warmup = warmup.unwrap_or(0.0) as u64;
    match r.tested_updates.iter().position(|&u| u > warmup) {
        Some(i) => &r.tests[i..],
        None => &[],
    }
}

/// The first trained test's SC.
fn first_trained(r: &PaperRun) -> Option<f64> {
    trained_tests(r).first().map(|t| t.1)
}

/// The best trained test's SC.
fn best_trained(r: &PaperRun) -> Option<f64> {
    trained_tests(r).iter().map(|t| t.1).reduce(f64::max)
}

/// One row: how far the run got; as shares of `passive`, its first trained
/// test (what the first updates made of the start), its best test and the
/// agent it chose; what that agent settled at against the optimum; and why
/// it stopped.
fn row(w: &mut String, label: &str, scenario: &str, r: &PaperRun, passive: f64) {
    let share = |sc: f64| format!("{:.1}%", 100.0 * sc / passive);
    let first = first_trained(r).map_or("—".into(), share);
    let best = best_trained(r).map_or("—".into(), share);
    let (episodes, _, wall) = r.logged;
    let noise = variance(r.noise_end);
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
        "| {label} | {scenario} | {} | {episodes} | {noise} | {:.1} h | {first} | {best} | {chosen} | {settled} | {state} |",
        r.seed,
        wall / 3600.0,
    );
}

/// Whether a finished run started from a clone (`bc_updates` > 0) rather
/// than from scratch.
fn warm_started(p: &Policy) -> bool {
    hyper(p, "bc_updates").is_some_and(|b| b > 0.0)
}

/// What the finished rows say against the target (97% of the optimum):
/// which reach it, and whether the agent that does is a trained actor (its
/// best test is the chosen score) or the clone it started from; and, when
/// no run trained from scratch reaches it, which came closest and why it
/// stopped.
fn reading(w: &mut String, runs: &[(String, PaperRun)]) {
    let mut reached = Vec::new();
    let mut closest: Option<(f64, String)> = None;
    let mut scratch_reached = false;
    let mut finished = 0;
    for (label, r) in runs {
        let Some(p) = &r.policy else { continue };
        finished += 1;
        let e = &p.meta.evaluation;
        let share = e.settled_served / e.optimum as f64;
        let at_target = share >= 0.97;
        if at_target {
            let by = if best_trained(r).is_some_and(|b| b >= e.score) {
                "a trained actor"
            } else {
                "the clone, which no trained actor's test matched"
            };
            reached.push(format!("{label} (seed {}: {by})", r.seed));
        }
        if !warm_started(p) {
            scratch_reached |= at_target;
            if closest.as_ref().is_none_or(|(c, _)| share > *c) {
                let what = format!(
                    "{label} (seed {}), settled at {:.1} of {} ({:.1}%), {}",
                    r.seed,
                    e.settled_served,
                    e.optimum,
                    100.0 * share,
                    why_stopped(p)
                );
                closest = Some((share, what));
            }
        }
    }
    if finished == 0 {
        return;
    }
    let _ = if reached.is_empty() {
        writeln!(
            w,
            "Of the finished runs, none settles at 97% of the optimum or more."
        )
    } else {
        writeln!(
            w,
            "Of the finished runs, these settle at 97% of the optimum or more: {}.",
            reached.join("; ")
        )
    };
    if let (false, Some((_, what))) = (scratch_reached, closest) {
        let _ = if reached.is_empty() {
            writeln!(
                w,
                "Of those trained from scratch (without a warm start), the closest is {what}."
            )
        } else {
            writeln!(
                w,
                "None of them was trained from scratch (without a warm start); of the runs that were, the closest is {what}."
            )
        };
    }
    w.push('\n');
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
    let mut shown: Vec<(String, PaperRun)> = Vec::new();
    for &s in scenarios {
        let Some(p) = passive(s) else { continue };
        let mut any = false;
        let mut block = String::new();
        let singles = VARIANTS.iter().map(|(v, _)| (v.to_string(), v.to_string()));
        for (label, name) in singles.chain(combined(&dir)) {
            for r in paper_runs(&dir.join(&name), s) {
                row(&mut block, &label, s, &r, p);
                shown.push((format!("{label} on {s}"), r));
                any = true;
            }
        }
        if any {
            for r in paper_runs(&out.join("paper"), s) {
                row(&mut lines, "none (the paper's recipe)", s, &r, p);
                shown.push((format!("the unchanged recipe on {s}"), r));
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
        "**One change at a time, at the paper's budget.** The paper's recipe with a single setting changed (`bringup/paper-ablation.sh VARIANT SCENARIO SEED [MINUTES]`, `results/paper/ablation/VARIANT/`), up to 10,000 episodes or 200 greedy tests without a better one (or the wall-time budget its state names, so that it ends within one session), beside the unchanged recipe's run: {}. Changes joined by + were made together, after the single ones. Columns as in the recipe's table above: *first trained test* is the actor's first greedy test after its first update (with a warm start, what the first updates made of the clone; with a critic warm-up, the first after it), *best trained test* the best of those from then on, *chosen* the episode score of the agent the run kept and *settled* its served count, against the static optimum; with a warm start the chosen agent can be the clone, which no tested actor beat.\n\n| change | scenario | seed | episodes | σ² at the end | wall time | first trained test / passive | best trained test / passive | chosen / passive | settled | state |\n|---|---|---|---|---|---|---|---|---|---|---|\n{lines}",
        changes.join("; ")
    );
    reading(w, &shown);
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
            w.contains("| none (the paper's recipe) | static-n5 | 1 | 500 | 0.600 | 5.0 h | 1.0% | 50.0% | — | — | running (500 of 10,000) |"),
            "{w}"
        );
        assert!(
            w.contains(
                "| warm | static-n5 | 1 | 200 | 0.600 | 2.0 h | 91.0% | 110.0% | — | — | running (200 of 10,000) |"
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
            .find("| warm + cartesian | static-n5 | 1 | 100 | 0.600 | 1.0 h | 99.0% | 99.0% | — |")
            .expect(&w);
        assert!(single < together, "{w}");
        assert!(!w.contains("bogus"), "{w}");
    }

    /// A committed sidecar: `rel` under the repository's `results/`.
    fn sidecar(rel: &str) -> Policy {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
        Policy::load(&root.join(rel)).unwrap()
    }

    fn finished(rel: &str, tests: &[f64]) -> PaperRun {
        PaperRun {
            seed: 1,
            policy: Some(sidecar(rel)),
            tests: tests.iter().map(|&t| (10.0, t)).collect(),
            tested_updates: vec![10; tests.len()],
            tested_noise: vec![0.6; tests.len()],
            logged: (10, 10, 1.0),
            noise_end: 0.6,
        }
    }

    #[test]
    fn the_reading_names_the_runs_at_the_target_and_whether_a_trained_actor_got_there() {
        // The warm + cartesian run settles at 81 of 81 by its clone (SC
        // 642,846); the unchanged recipe at 51.2.
        let clone = "paper/ablation/warm+cartesian/static-n5-s1.toml";
        let runs = vec![
            ("kept".to_string(), finished(clone, &[340_088.0])),
            ("learnt".to_string(), finished(clone, &[642_846.0])),
            (
                "paper".to_string(),
                finished("paper/static-n5-s1.toml", &[1.0]),
            ),
            (
                "running".to_string(),
                PaperRun {
                    policy: None,
                    ..finished(clone, &[1.0])
                },
            ),
        ];
        let mut w = String::new();
        reading(&mut w, &runs);
        assert!(
            w.contains("kept (seed 1: the clone, which no trained actor's test matched)"),
            "{w}"
        );
        assert!(w.contains("learnt (seed 1: a trained actor)"), "{w}");
        assert!(
            w.contains(
                "None of them was trained from scratch (without a warm start); of the runs that were, the closest is paper (seed 1), settled at 51.2 of 81 (63.2%), finished (200 tests without a better one)."
            ),
            "{w}"
        );
        assert!(
            !w.contains("paper (seed 1:") && !w.contains("running"),
            "{w}"
        );
        let mut w = String::new();
        reading(&mut w, &runs[2..]);
        assert!(w.contains("none settles at 97%"), "{w}");
        assert!(
            w.contains("Of those trained from scratch (without a warm start), the closest is paper (seed 1)"),
            "{w}"
        );
        let mut w = String::new();
        reading(&mut w, &runs[3..]);
        assert!(w.is_empty(), "nothing finished, nothing to read: {w}");
    }

    #[test]
    fn the_first_trained_test_is_the_first_after_the_critic_warm_up() {
        let mut r = finished("paper/static-n5-s1.toml", &[5.0, 6.0, 7.0]);
        r.tested_updates = vec![100, 5_000, 5_001];
        assert_eq!(
            first_trained(&r),
            Some(5.0),
            "no warm-up named: the first test"
        );
        // This run held its actor for 5,000 updates.
        r.policy = Some(sidecar(
            "paper/ablation/warm+cartesian+critic/static-n5-s1.toml",
        ));
        assert_eq!(first_trained(&r), Some(7.0));
        assert_eq!(
            best_trained(&r),
            Some(7.0),
            "the clone's tests are not the learner's"
        );
        // A warm-up run whose clone scores the target is the clone's.
        let mut w = String::new();
        let clone = finished(
            "paper/ablation/warm+cartesian+critic/static-n5-s1.toml",
            &[642_846.0, 1.0],
        );
        let clone = PaperRun {
            tested_updates: vec![10, 5_001],
            ..clone
        };
        reading(&mut w, &[("held".to_string(), clone)]);
        assert!(w.contains("held (seed 1: the clone"), "{w}");
    }
}
