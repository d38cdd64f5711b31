//! The policy file without libtorch: round trip, refusal of bad files, and the
//! `policy:FILE` controller through `uavreg eval`.

use std::path::{Path, PathBuf};
use std::process::Command;

use uavreg::env::{ActionDecoding, Block, StateLayout};
use uavreg::policy::file::{
    ActionMeta, ActorMeta, EvalMeta, FORMAT, PolicyMeta, ScenarioRef, TrainingMeta,
};
use uavreg::policy::{ActorWeights, EdgeRule, Normalization, Policy};
use uavreg::scenario::Scenario;

mod common;

fn weights(sdim: usize, adim: usize, seed: u32) -> ActorWeights {
    common::xorshift_weights(
        &[sdim, 16, 8, adim],
        seed.wrapping_mul(2_654_435_761) | 1,
        0.4,
    )
}

fn meta(name: &str, uavs: usize) -> PolicyMeta {
    let layout = StateLayout {
        block: Block::Energy,
        time: false,
    };
    PolicyMeta {
        format: FORMAT.into(),
        name: name.into(),
        weights: format!("{name}.safetensors"),
        scenario: ScenarioRef {
            name: "quit-n5".into(),
            sha256: "0".repeat(64),
            uavs,
            layout,
            state_dim: 3 * uavs,
            action_dim: 2 * uavs,
        },
        normalization: Normalization {
            mean: [vec![5.0; 2 * uavs], vec![1075.0; uavs]].concat(),
            scale: [vec![5.0; 2 * uavs], vec![925.0; uavs]].concat(),
        },
        action: ActionMeta {
            d_max: 1.0,
            edge: EdgeRule::Shorten,
            decoding: ActionDecoding::Polar,
        },
        actor: ActorMeta {
            hidden: vec![16, 8],
        },
        training: TrainingMeta::default(),
        evaluation: EvalMeta::default(),
        residual: None,
    }
}

fn uavreg(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_uavreg"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn quit_n5() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("bringup/scenarios/quit-n5.toml")
}

#[test]
fn round_trip_keeps_meta_and_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let side = dir.path().join("p.toml");
    let w = weights(15, 10, 7);
    Policy::save(&side, &meta("p", 5), &w).unwrap();
    let back = Policy::load(&side).unwrap();
    assert_eq!(back.meta, meta("p", 5));
    assert_eq!(back.weights, w);
    let s = Scenario::load(&quit_n5()).unwrap();
    let state: Vec<f64> = (0..15)
        .map(|i| {
            if i < 10 {
                i as f64 * 0.9
            } else {
                400.0 + 100.0 * i as f64
            }
        })
        .collect();
    let a = back.actor.act(&state);
    assert_eq!(a.len(), 10);
    assert!(a.iter().all(|v| v.abs() <= 1.0));
    assert!(back.check_fits(&s.config, None).unwrap().is_none());
}

#[test]
fn both_decodings_round_trip_and_old_sidecars_load_as_polar() {
    use uavreg::control::trained::PolicyController;
    use uavreg::model::Point;
    let dir = tempfile::tempdir().unwrap();
    let w = weights(15, 10, 7);
    let state: Vec<f64> = (0..15)
        .map(|i| if i < 10 { 1.0 + i as f64 * 0.8 } else { 900.0 })
        .collect();
    let at: Vec<Point> = (0..5).map(|i| Point::new(state[i], state[5 + i])).collect();
    let mut moves = Vec::new();
    for decoding in [ActionDecoding::Polar, ActionDecoding::Cartesian] {
        let side = dir.path().join(format!("{}.toml", decoding.name()));
        let mut m = meta(decoding.name(), 5);
        m.weights = format!("{}.safetensors", decoding.name());
        m.action.decoding = decoding;
        Policy::save(&side, &m, &w).unwrap();
        let back = Policy::load(&side).unwrap();
        assert_eq!(back.meta.action.decoding, decoding);
        // The controller decodes with the policy's own decoding.
        let c = PolicyController::new(back.clone());
        let got = c.moves_for(&state, &at, 10.0);
        let want = decoding.decode(&back.actor.act(&state), 1.0);
        assert_eq!(got, want);
        moves.push(got);
    }
    assert_ne!(
        moves[0], moves[1],
        "the decodings differ on the same output"
    );
    // A sidecar written before the field existed is polar.
    let text = std::fs::read_to_string(dir.path().join("cartesian.toml")).unwrap();
    let old: String = text
        .lines()
        .filter(|l| !l.starts_with("decoding"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(!old.contains("decoding"));
    let side = dir.path().join("old.toml");
    std::fs::write(&side, old).unwrap();
    assert_eq!(
        Policy::load(&side).unwrap().meta.action.decoding,
        ActionDecoding::Polar
    );
}

#[test]
fn mismatched_and_corrupt_policies_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let s = Scenario::load(&quit_n5()).unwrap();
    // Four UAVs for a five-UAV scenario.
    let four = dir.path().join("four.toml");
    Policy::save(&four, &meta("four", 4), &weights(12, 8, 1)).unwrap();
    let e = Policy::load(&four)
        .unwrap()
        .check_fits(&s.config, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("drives 4 UAVs but scenario quit-n5 has 5"),
        "{e}"
    );
    // Corrupt weights.
    let bad = dir.path().join("bad.toml");
    Policy::save(&bad, &meta("bad", 5), &weights(15, 10, 2)).unwrap();
    std::fs::write(dir.path().join("bad.safetensors"), b"not a tensor file").unwrap();
    let e = Policy::load(&bad).unwrap_err().to_string();
    assert!(
        e.contains("bad.safetensors") && e.contains("not a safetensors file"),
        "{e}"
    );
    assert!(!e.contains('\n'));
    // Weights that do not fit the sidecar.
    let odd = dir.path().join("odd.toml");
    Policy::save(&odd, &meta("odd", 5), &weights(14, 10, 3)).unwrap();
    assert!(
        Policy::load(&odd)
            .unwrap_err()
            .to_string()
            .contains("the weights map 14 → 10")
    );
    // A sidecar that is not one.
    let junk = dir.path().join("junk.toml");
    std::fs::write(&junk, "format = 3\n").unwrap();
    assert!(
        Policy::load(&junk)
            .unwrap_err()
            .to_string()
            .starts_with(&format!("{}: not a policy sidecar", junk.display()))
    );
}

#[test]
fn eval_runs_a_policy_and_refuses_a_misfit_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let ok = dir.path().join("ok.toml");
    Policy::save(&ok, &meta("ok", 5), &weights(15, 10, 5)).unwrap();
    let o = uavreg(&[
        "eval",
        "--scenario",
        quit_n5().to_str().unwrap(),
        "--controller",
        &format!("policy:{}", ok.display()),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["served"].as_array().unwrap().len(),
        101,
        "edge shortening keeps all 100 steps"
    );
    assert_eq!(v["controller"], "policy:ok");
    let four = dir.path().join("four.toml");
    Policy::save(&four, &meta("four", 4), &weights(12, 8, 1)).unwrap();
    let o = uavreg(&[
        "eval",
        "--scenario",
        quit_n5().to_str().unwrap(),
        "--controller",
        &format!("policy:{}", four.display()),
    ]);
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("drives 4 UAVs"), "{err}");
    let o = uavreg(&[
        "eval",
        "--scenario",
        quit_n5().to_str().unwrap(),
        "--controller",
        "policy:/nonexistent.toml",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(String::from_utf8(o.stderr).unwrap().lines().count(), 1);
}

/// The shipped policies' sidecars in `root/policies`: not the schedules,
/// nor an RL stage's trained actor (`NAME-rl`) a `tune` run left there.
fn shipped_sidecars(root: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(root.join("policies"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let file = p.file_name().unwrap().to_string_lossy();
            file.ends_with(".toml")
                && !file.ends_with(".schedule.toml")
                && !file.ends_with("-rl.toml")
        })
        .collect()
}

#[test]
fn every_shipped_policy_loads_fits_its_scenario_and_runs() {
    use uavreg::control::passive::Passive;
    use uavreg::control::trained::PolicyController;
    use uavreg::env::Env;
    use uavreg::episode::run_episode;
    use uavreg::measure::transition_gain;
    use uavreg::policy::file::sha256_hex;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut names = Vec::new();
    for path in shipped_sidecars(root) {
        let p = Policy::load(&path).unwrap_or_else(|e| panic!("{e}"));
        // The table's scenarios, or a schedule stage's (bringup/scenarios/stages).
        let scenario_path = ["bringup/scenarios", "bringup/scenarios/stages"]
            .iter()
            .map(|d| root.join(d).join(format!("{}.toml", p.meta.scenario.name)))
            .find(|f| f.exists())
            .unwrap_or_else(|| panic!("{}: no scenario file", path.display()));
        let s = Scenario::load(&scenario_path).unwrap();
        let hash = sha256_hex(&std::fs::read(&scenario_path).unwrap());
        assert_eq!(
            p.check_fits(&s.config, Some(&hash)),
            Ok(None),
            "{}",
            path.display()
        );
        let mut env = Env::new(s.config.clone());
        let ep = run_episode(&mut env, &mut PolicyController::new(p.clone()));
        assert_eq!(
            ep.served.len(),
            101,
            "{}: a shortening policy never ends early",
            path.display()
        );
        // The sidecar's evaluation is what the policy does.
        let pp = &s.config.params;
        let sc = uavreg::measure::episode_score(&ep.served, pp.beta, pp.horizon);
        assert!(
            (sc - p.meta.evaluation.score).abs() < 1e-6,
            "{}: {sc} vs {}",
            path.display(),
            p.meta.evaluation.score
        );
        // So are its passive score, gain and window, re-derived here.
        let passive = run_episode(&mut env, &mut Passive::default());
        let e = &p.meta.evaluation;
        let ps = uavreg::measure::episode_score(&passive.served, pp.beta, pp.horizon);
        assert!(
            (ps - e.passive_score).abs() < 1e-6,
            "{}: passive {ps} vs {}",
            path.display(),
            e.passive_score
        );
        let g = transition_gain(
            &passive.served,
            &passive.changes,
            &ep.served,
            &ep.changes,
            pp.beta,
        );
        assert_eq!(
            g.map(|g| [g.from, g.to]),
            e.window,
            "{}: window",
            path.display()
        );
        match (g, e.gain) {
            (Some(g), Some(want)) => assert!(
                (g.gain - want).abs() < 1e-12,
                "{}: gain {} vs {want}",
                path.display(),
                g.gain
            ),
            (None, None) => {}
            (g, want) => panic!("{}: gain {g:?} vs {want:?}", path.display()),
        }
        names.push(p.meta.name.clone());
    }
    assert!(
        names.iter().any(|n| n == "quit-n5"),
        "the main job's policy is shipped"
    );
}

#[test]
fn every_shipped_command_runs_the_papers_learner_before_its_search() {
    // The shipped recipe (docs/training.md): TD3 in the APC structure over
    // the training days, then the search, then the validation step. The
    // stage's episode log ships beside the policy; its trained actor,
    // NAME-rl, does not (.gitignore).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut checked = 0;
    for path in shipped_sidecars(root) {
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        let p = Policy::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let t = &p.meta.training;
        assert!(
            t.command.starts_with("uavreg tune "),
            "{file}: {}",
            t.command
        );
        let episodes = t.hyperparameters["rl_episodes"].as_integer().unwrap();
        assert!(episodes > 0, "{file}: no RL stage");
        assert!(
            t.command.contains(&format!("--rl-episodes {episodes}")),
            "{file}: {}",
            t.command
        );
        let rl = t.hyperparameters["rl"].as_table().unwrap();
        assert_eq!(rl["algorithm"].as_str(), Some("apc"), "{file}");
        assert_eq!(rl["td3"].as_bool(), Some(true), "{file}");
        assert!(t.updates > 0, "{file}: the stage made no update");
        let log = std::fs::read_to_string(path.with_extension("log.csv"))
            .unwrap_or_else(|e| panic!("{file}: the RL stage's log: {e}"));
        let rows: Vec<&str> = log.lines().skip(1).filter(|l| !l.is_empty()).collect();
        assert_eq!(rows.len() as i64, episodes, "{file}: episodes logged");
        let tests = rows
            .iter()
            .filter(|r| r.rsplit(',').next().is_some_and(|s| !s.is_empty()))
            .count();
        assert!(tests > 0, "{file}: the stage never tested its actor");
        checked += 1;
    }
    assert!(checked >= 17, "{checked} shipped policies");
}
