//! Families of days and held-out evaluation from the command line and the
//! library: drawn days, `eval --draws`, `uavreg tune` and its sidecar, the
//! observed planner and the residual policies on it, the runtime guard.

use std::path::Path;
use std::process::{Command, Output};
use std::sync::Arc;

use serde_json::Value;
use uavreg::control::guard::{GuardConfig, Guarded};
use uavreg::control::trained::PolicyController;
use uavreg::control::{Controller, model_based};
use uavreg::env::Env;
use uavreg::episode::run_episode;
use uavreg::heldout::{HELD_OUT_FIRST, summarise};
use uavreg::measure::episode_score;
use uavreg::policy::Policy;
use uavreg::scenario::Scenario;

fn uavreg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uavreg"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run uavreg")
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn load(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("bringup/scenarios/{name}.toml"));
    Scenario::load(&p).unwrap()
}

fn score(s: &Scenario, c: &mut dyn Controller) -> f64 {
    let mut env = Env::new(Arc::clone(&s.config));
    let ep = run_episode(&mut env, c);
    let p = &s.config.params;
    episode_score(&ep.served, p.beta, p.horizon)
}

#[test]
fn users_of_a_draw_differ_from_the_file_and_repeat() {
    let file = ok(&uavreg(&[
        "users",
        "--scenario",
        "bringup/scenarios/quit-n5.toml",
    ]));
    let zero = ok(&uavreg(&[
        "users",
        "--scenario",
        "bringup/scenarios/quit-n5.toml",
        "--draw",
        "0",
    ]));
    let a = ok(&uavreg(&[
        "users",
        "--scenario",
        "bringup/scenarios/quit-n5.toml",
        "--draw",
        "7",
    ]));
    let b = ok(&uavreg(&[
        "users",
        "--scenario",
        "bringup/scenarios/quit-n5.toml",
        "--draw",
        "7",
    ]));
    assert_eq!(file, zero);
    assert_eq!(a, b);
    assert_ne!(a, file);
    assert_eq!(a.lines().count(), file.lines().count());
}

#[test]
fn eval_names_its_draw_and_a_drawn_quit_moves_the_low_battery() {
    let out = ok(&uavreg(&[
        "eval",
        "--scenario",
        "bringup/scenarios/quit-n5.toml",
        "--controller",
        "passive",
        "--draw",
        "1000003",
        "--json",
    ]));
    let v: Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["draw"], 1_000_003);
    let day = load("quit-n5").drawn(1_000_003).unwrap();
    let low: Vec<usize> = (0..5)
        .filter(|&i| day.config.uavs[i].energy < day.config.params.e_cap)
        .collect();
    assert_eq!(low.len(), 1);
    let e = day.config.uavs[low[0]].energy;
    assert!((250.0..=600.0).contains(&e), "{e}");
}

#[test]
fn eval_over_draws_summarises_every_day_and_refuses_a_bad_seed() {
    let out = ok(&uavreg(&[
        "eval",
        "--scenario",
        "bringup/scenarios/static-n3.toml",
        "--controller",
        "passive",
        "--draws",
        "3",
        "--json",
    ]));
    let v: Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["seed"], HELD_OUT_FIRST);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r["draw"], HELD_OUT_FIRST + k as u64);
        // Passive tested against itself: the same score.
        assert_eq!(r["scores"][0], r["passive"]);
    }
    let s = &v["summary"][0];
    assert_eq!(s["vs_passive"]["mean"], 1.0);
    assert_eq!(s["vs_passive"]["at_least_one"], 1.0);
    // Each day matches a single `eval --draw`.
    let one = ok(&uavreg(&[
        "eval",
        "--scenario",
        "bringup/scenarios/static-n3.toml",
        "--controller",
        "planner:1",
        "--draw",
        &(HELD_OUT_FIRST + 1).to_string(),
        "--json",
    ]));
    let one: Value = serde_json::from_str(one.trim()).unwrap();
    assert_eq!(one["score"], rows[1]["planner"]);
    let text = ok(&uavreg(&[
        "eval",
        "--scenario",
        "bringup/scenarios/static-n3.toml",
        "--controller",
        "passive",
        "--draws",
        "2",
    ]));
    assert!(text.contains("≥ passive"), "{text}");
    assert!(text.lines().any(|l| l.starts_with("planner:1")), "{text}");
    let bad = uavreg(&[
        "eval",
        "--scenario",
        "bringup/scenarios/static-n3.toml",
        "--controller",
        "passive",
        "--draws",
        "2",
        "--seed",
        "0",
    ]);
    assert!(!bad.status.success());
}

#[test]
fn the_observed_planner_is_planner_1_on_a_drawn_quit_and_join_day() {
    for (name, draw) in [("quit-n5", 1_000_002), ("join-n4", 1_000_004)] {
        let day = load(name).drawn(draw).unwrap();
        let search = Default::default();
        let mut a = model_based("planner:1", search).unwrap();
        let mut b = model_based("planner:1:observed", search).unwrap();
        assert_eq!(score(&day, a.as_mut()), score(&day, b.as_mut()), "{name}");
    }
}

#[test]
fn the_forecasting_planner_foresees_a_moving_day_as_planner_1_does() {
    // A day whose hot spots move: the observed planner only follows the
    // users, the forecasting one places for the next snapshot from the
    // users now and the family's motion, as planner:1 does from the day's
    // schedule.
    let day = load("dyn-n4").drawn(3).unwrap();
    let search = Default::default();
    let mut full = model_based("planner:1", search).unwrap();
    let mut seen = model_based("planner:1:observed", search).unwrap();
    let mut fore = model_based("planner:1:forecast", search).unwrap();
    let (full, seen, fore) = (
        score(&day, full.as_mut()),
        score(&day, seen.as_mut()),
        score(&day, fore.as_mut()),
    );
    assert!(fore > seen, "forecast {fore} vs observed {seen}");
    assert!(
        (fore / full - 1.0).abs() < 0.005,
        "forecast {fore} vs planner:1 {full}"
    );
    // The shipped dyn-n4 policy carries that motion and forecasts with it.
    let p = Policy::load(Path::new("policies/dyn-n4.toml")).unwrap();
    let r = p.meta.residual.as_ref().expect("a residual policy");
    assert_eq!(r.base, "planner:1:forecast");
    assert_eq!(
        r.motion.as_ref().unwrap(),
        &load("dyn-n4").config.crowd.spot_motion().unwrap()
    );
}

#[test]
fn a_residual_policy_with_a_zero_actor_is_its_base() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("q");
    ok(&uavreg(&[
        "tune",
        "--scenario",
        "bringup/scenarios/quit-n4.toml",
        "--out",
        out.to_str().unwrap(),
        "--days",
        "2",
        "--validation-days",
        "2",
        "--generations",
        "0",
    ]));
    let p = Policy::load(&out.with_extension("toml")).unwrap();
    assert!(
        p.weights
            .layers
            .last()
            .unwrap()
            .weight
            .iter()
            .all(|w| *w == 0.0)
    );
    let s = load("quit-n4");
    let mut base = model_based("planner:1:observed", Default::default()).unwrap();
    let mut pol = PolicyController::new(p);
    assert_eq!(score(&s, &mut pol), score(&s, base.as_mut()));
}

#[test]
fn tune_writes_a_policy_its_sidecar_command_reproduces() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a");
    let args = |o: &Path| {
        vec![
            "tune".to_string(),
            "--scenario".into(),
            "bringup/scenarios/quit-n4.toml".into(),
            "--out".into(),
            o.display().to_string(),
            "--days".into(),
            "3".into(),
            "--generations".into(),
            "4".into(),
            "--sigma".into(),
            "0.001".into(),
            "--validation-days".into(),
            "0".into(),
        ]
    };
    let a: Vec<String> = args(&out);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    ok(&uavreg(&a));
    let p = Policy::load(&out.with_extension("toml")).unwrap();
    let cmd = p.meta.training.command.clone();
    assert!(cmd.starts_with("uavreg tune "), "{cmd}");
    assert_eq!(p.meta.training.algorithm, "residual+family-search");
    assert!(p.meta.residual.is_some());
    // The sidecar's command, run again into another place, gives the same
    // weights.
    let words: Vec<String> = cmd
        .split_whitespace()
        .skip(1)
        .map(|w| {
            if w == out.display().to_string() {
                dir.path().join("b").display().to_string()
            } else {
                w.to_string()
            }
        })
        .collect();
    let words: Vec<&str> = words.iter().map(String::as_str).collect();
    ok(&uavreg(&words));
    let q = Policy::load(&dir.path().join("b.toml")).unwrap();
    assert_eq!(p.weights, q.weights);
    // The search log has one row per generation.
    let log = std::fs::read_to_string(out.with_extension("search.csv")).unwrap();
    assert_eq!(log.lines().count(), 1 + 4);
    // Training days that reach the held-out seeds are refused.
    let bad = uavreg(&[
        "tune",
        "--scenario",
        "bringup/scenarios/quit-n4.toml",
        "--out",
        dir.path().join("c").to_str().unwrap(),
        "--first-day",
        &(HELD_OUT_FIRST - 1).to_string(),
        "--days",
        "2",
    ]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("held-out"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn the_guard_lifts_a_blind_policy_on_a_day_it_was_not_trained_for() {
    // A blind actor of the quit-n5 file, run on a day whose low battery is
    // on another UAV, under the guard: passive takes over, and the guarded
    // run scores far above the unguarded one.
    let blind = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/blind-quit-n5.toml");
    let p = Policy::load(&blind).unwrap();
    assert!(p.meta.residual.is_none());
    let day = load("quit-n5").drawn(1_000_003).unwrap();
    let plain = score(&day, &mut PolicyController::new(p.clone()));
    let mut g = Guarded::new(PolicyController::new(p), GuardConfig::default());
    let guarded = score(&day, &mut g);
    let passive = score(
        &day,
        model_based("passive", Default::default()).unwrap().as_mut(),
    );
    assert!(!g.guard_switches().is_empty());
    assert!(guarded > plain, "{guarded} vs {plain}");
    assert!(guarded > 0.9 * passive, "{guarded} vs passive {passive}");
}

#[test]
fn summaries_of_rows_count_days_at_or_above_passive() {
    use uavreg::heldout::DrawRow;
    let row = |s: f64, p: f64| DrawRow {
        draw: 0,
        scores: vec![s],
        passive: p,
        planner: p,
        terminated: vec![false],
        takeovers: vec![0],
    };
    let rows = [row(10.0, 10.0), row(9.0, 10.0), row(12.0, 10.0)];
    let (p, _) = summarise(&rows, 0);
    assert!((p.at_least_one - 2.0 / 3.0).abs() < 1e-12);
    assert_eq!(p.worst_at, 1);
    assert!((p.mean - (1.0 + 0.9 + 1.2) / 3.0).abs() < 1e-12);
}

/// The residual policy of `tune --generations 0` on quit-n4, its output
/// layer's biases set to `bias` (so that its actor outputs tanh(bias) in
/// every state), and the family settings of two training days.
fn constant_residual(bias: &[f32]) -> (Policy, uavreg::learn::family::FamilySettings) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c");
    ok(&uavreg(&[
        "tune",
        "--scenario",
        "bringup/scenarios/quit-n4.toml",
        "--out",
        out.to_str().unwrap(),
        "--days",
        "2",
        "--validation-days",
        "0",
        "--generations",
        "0",
        "--scale",
        "0.2",
    ]));
    let p = Policy::load(&out.with_extension("toml")).unwrap();
    let mut w = p.weights.clone();
    w.layers.last_mut().unwrap().bias = bias.to_vec();
    let p = uavreg::learn::family::policy_from(&p.meta, &w).unwrap();
    let settings = uavreg::learn::family::FamilySettings {
        days: 2,
        first_day: 1,
        hidden: vec![64, 64],
        residual: p.meta.residual.clone().unwrap(),
        validation_days: 0,
        min_gain: 0.0,
        init_seed: 1,
        search: uavreg::learn::search::SearchSettings {
            generations: 0,
            directions: 1,
            sigma: 0.0,
            step: 0.5,
            top: 1,
            threads: 1,
            seed: 1,
            max_seconds: 0.0,
        },
    };
    (p, settings)
}

#[test]
fn the_trainers_family_task_moves_the_fleet_as_the_policy_file_does() {
    use uavreg::learn::family::{Days, FamilyTask};
    // Per UAV a different correction, some at the ±1 clamp.
    let bias = [0.3f32, -0.8, 1.5, 0.0, -0.2, 0.6, -3.0, 0.1];
    let (policy, settings) = constant_residual(&bias);
    let family = load("quit-n4");
    let days = Days::draw(&family, &settings).unwrap();
    for (k, seed) in [1u64, 2].into_iter().enumerate() {
        // The policy file, run on the day as eval runs it.
        let day = family.drawn(seed).unwrap();
        let mut env = Env::new(Arc::clone(&day.config));
        let ep = run_episode(&mut env, &mut PolicyController::new(policy.clone()));
        let mut base = model_based("planner:1:observed", Default::default()).unwrap();
        let base_ep = run_episode(&mut env, base.as_mut());
        // The trainer's task on the same day, stepped with the actor.
        let mut task = FamilyTask::new(Arc::clone(&days.train), settings.residual.clone()).unwrap();
        let mut state = task.reset(k);
        let mut served = vec![task.env().served()];
        let mut advantage = 0.0;
        while !task.env().is_done() {
            let step = task.step(&policy.actor.act(&state));
            served.push(step.served);
            advantage += step.reward;
            state = step.observation;
        }
        assert_eq!(served, ep.served, "day {seed}");
        assert_ne!(
            ep.served, base_ep.served,
            "day {seed}: the correction moves nothing"
        );
        // Its rewards are the step's less the base's at the same epoch.
        let (p, n_users) = (&day.config.params, env.users().len() as f64);
        let r = |s: &[usize]| -> f64 {
            s[1..]
                .iter()
                .map(|&n| (n as f64 / n_users).powf(p.beta))
                .sum()
        };
        let want = r(&ep.served) - r(&base_ep.served);
        assert!((advantage - want).abs() < 1e-9, "{advantage} vs {want}");
    }
}

#[cfg(not(feature = "train"))]
#[test]
fn tune_without_the_trainer_refuses_an_rl_stage_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let o = uavreg(&[
        "tune",
        "--scenario",
        "bringup/scenarios/quit-n4.toml",
        "--out",
        dir.path().join("x").to_str().unwrap(),
        "--days",
        "2",
        "--rl-episodes",
        "5",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--features train"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!dir.path().join("x.toml").exists());
}

#[test]
fn eval_with_scores_more_controllers_on_the_same_days() {
    let o = ok(&uavreg(&[
        "eval",
        "--scenario",
        "bringup/scenarios/quit-n4.toml",
        "--controller",
        "passive",
        "--with",
        "planner:1",
        "--with",
        "hold",
        "--draws",
        "2",
        "--json",
    ]));
    let v: Value = serde_json::from_str(&o).unwrap();
    let names: Vec<&str> = v["controllers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["passive", "planner:1", "hold", "passive", "planner:1"]
    );
    for row in v["rows"].as_array().unwrap() {
        let scores: Vec<f64> = row["scores"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_f64().unwrap())
            .collect();
        // Each controller scores as its reference run does on that day.
        assert_eq!(scores[0], row["passive"].as_f64().unwrap());
        assert_eq!(scores[1], row["planner"].as_f64().unwrap());
        assert!(scores[2] < scores[0], "hold below passive: {scores:?}");
    }
    // Without --draws there is nothing to compare on.
    let bad = uavreg(&[
        "eval",
        "--scenario",
        "bringup/scenarios/quit-n4.toml",
        "--controller",
        "passive",
        "--with",
        "hold",
    ]);
    assert!(!bad.status.success());
}
