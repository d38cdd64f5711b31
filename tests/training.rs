//! The trainer (feature `train`): the tch/nalgebra parity of the actor, the
//! APC plumbing, and learning a small scenario within 60 s.
#![cfg(feature = "train")]

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use uavreg::control::optimum::{SearchConfig, static_optimum};
use uavreg::env::ActionDecoding;
use uavreg::learn::config::{Algorithm, TrainConfig};
use uavreg::learn::ddpg::Learner;
use uavreg::learn::host;
use uavreg::model::{AccessModel, Point};
use uavreg::policy::{Actor, Normalization};
use uavreg::scenario::Scenario;

fn scenario(rel: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

#[test]
fn nalgebra_actor_equals_tch_actor() {
    let s = scenario("bringup/scenarios/quit-n6.toml");
    let cfg = TrainConfig::default();
    let n = s.config.uavs.len();
    let learner = Learner::new(&cfg, 3 * n, 2 * n).unwrap();
    let norm = Normalization::for_scenario(&s.config);
    let actor = Actor::new(&learner.actor_weights(), &norm).unwrap();
    // Random-looking raw states over the physical ranges.
    let mut worst: f64 = 0.0;
    let mut worst_move: f64 = 0.0;
    for k in 0..64 {
        let raw: Vec<f64> = (0..3 * n)
            .map(|i| {
                let u = ((k * 37 + i * 11) % 101) as f64 / 100.0;
                if i < 2 * n {
                    10.0 * u
                } else {
                    150.0 + 1850.0 * u
                }
            })
            .collect();
        let normed: Vec<f32> = norm.apply(&raw).iter().map(|&x| x as f32).collect();
        let t = learner.actor_forward(&normed);
        let a = actor.act(&raw);
        for (x, y) in a.iter().zip(&t) {
            worst = worst.max((x - f64::from(*y)).abs());
        }
        // Decoded either way, the two give the same moves.
        let t64: Vec<f64> = t.iter().map(|&v| f64::from(v)).collect();
        for decoding in [ActionDecoding::Polar, ActionDecoding::Cartesian] {
            for (m, n) in decoding
                .decode(&a, 1.0)
                .iter()
                .zip(decoding.decode(&t64, 1.0))
            {
                let (p, q) = (
                    Point::new(0.0, 0.0).moved(m.direction, m.distance),
                    Point::new(0.0, 0.0).moved(n.direction, n.distance),
                );
                worst_move = worst_move.max(p.dist(q));
            }
        }
    }
    assert!(worst < 1e-5, "largest difference {worst}");
    assert!(worst_move < 1e-4, "largest move difference {worst_move}");
}

fn small(cfg: TrainConfig) -> TrainConfig {
    TrainConfig {
        hidden: vec![64, 64],
        batch: 64,
        warmup: 64,
        buffer: 100_000,
        ..cfg
    }
}

#[test]
fn apc_workers_all_deliver_and_get_newer_parameters() {
    let s = scenario("tests/data/one-uav.toml");
    let cfg = small(TrainConfig {
        algorithm: Algorithm::Apc,
        workers: 3,
        episodes: 24,
        demo_episodes: 0,
        bc_updates: 0,
        patience: 0,
        ..TrainConfig::default()
    });
    let mut seen = 0;
    let r = host::run(&s.config, &cfg, &AtomicBool::new(false), &mut |_| seen += 1).unwrap();
    assert_eq!(r.log.len(), 24);
    assert_eq!(seen, 24);
    let mut versions: BTreeMap<usize, Vec<u64>> = BTreeMap::new();
    for e in &r.log {
        versions.entry(e.worker).or_default().push(e.actor_version);
    }
    assert_eq!(
        versions.keys().copied().collect::<Vec<_>>(),
        vec![0, 1, 2],
        "every worker's episodes reach the host"
    );
    for (w, v) in &versions {
        assert!(
            v.windows(2).all(|p| p[0] <= p[1]),
            "worker {w} got older parameters: {v:?}"
        );
        assert!(
            v.last() > v.first(),
            "worker {w} never got newer parameters: {v:?}"
        );
    }
    // The host kept its update-per-step ratio.
    assert!(r.updates as f64 <= cfg.updates_per_step * r.steps as f64 + 1.0);
    assert!(r.updates > 0);
}

#[test]
fn ddpg_learns_one_uav_to_90_percent_of_its_optimum_in_60_s() {
    let s = scenario("tests/data/one-uav.toml");
    let access = AccessModel::new(&s.config.params);
    let optimum = static_optimum(
        &access,
        s.config.crowd.initial(),
        1,
        10.0,
        &SearchConfig::default(),
        None,
    )
    .served;
    assert_eq!(optimum, 20);
    let cfg = small(TrainConfig {
        algorithm: Algorithm::Ddpg,
        max_minutes: 1.0,
        episodes: 10_000,
        demo_episodes: 0,
        bc_updates: 0,
        actor_lr: 1e-3,
        critic_lr: 1e-3,
        tau: 0.01,
        patience: 0,
        ..TrainConfig::default()
    });
    let r = host::run(&s.config, &cfg, &AtomicBool::new(false), &mut |_| {}).unwrap();
    assert!(r.wall_s < 75.0);
    let norm = Normalization::for_scenario(&s.config);
    let config = Arc::clone(&s.config);
    let best = r
        .candidates
        .iter()
        .map(|c| &c.weights)
        .chain(std::iter::once(&r.last))
        .map(|w| host::greedy(&config, w, &norm, &cfg).1)
        .map(|served| served[served.len() - 10..].iter().sum::<usize>() as f64 / 10.0)
        .fold(0.0, f64::max);
    assert!(
        best >= 0.9 * optimum as f64,
        "settled at {best} of {optimum}"
    );
}

#[test]
fn td3_target_takes_the_smaller_twin_and_clips_its_smoothing() {
    use tch::Tensor;
    let (sdim, adim) = (3, 2);
    let cfg = TrainConfig {
        td3: true,
        target_noise: 0.0,
        hidden: vec![8, 8],
        ..TrainConfig::default()
    };
    let mut learner = Learner::new(&cfg, sdim, adim).unwrap();
    let s2 = Tensor::from_slice(&[0.1f32, -0.2, 0.3, 0.5, 0.4, -0.9]).view([2, 3]);
    let r = Tensor::from_slice(&[1.0f32, 0.25]).view([2, 1]);
    let disc = Tensor::from_slice(&[0.9f32, 0.0]).view([2, 1]);
    // By hand: y = r + disc · min(Q'_1, Q'_2)(s', μ'(s')), noise off.
    let a2 = learner.target_action(&s2);
    let q = learner.target_critics(&s2, &a2);
    assert_eq!(q.len(), 2, "twin critics");
    let q1 = Vec::<f32>::try_from(q[0].flatten(0, -1)).unwrap();
    let q2 = Vec::<f32>::try_from(q[1].flatten(0, -1)).unwrap();
    assert_ne!(q1, q2, "the twins start apart");
    let y = Vec::<f32>::try_from(learner.td_target(&r, &disc, &s2).flatten(0, -1)).unwrap();
    let want = [1.0 + 0.9 * q1[0].min(q2[0]), 0.25];
    for (a, b) in y.iter().zip(want) {
        assert!((a - b).abs() < 1e-6, "{y:?} vs {want:?}");
    }
    // Smoothing: noise of sd 10 clipped to ±0.05 around μ'(s'), in [−1, 1].
    let mut noisy = Learner::new(
        &TrainConfig {
            target_noise: 10.0,
            target_noise_clip: 0.05,
            ..cfg.clone()
        },
        sdim,
        adim,
    )
    .unwrap();
    let mu = Vec::<f32>::try_from(noisy.target_action(&s2).flatten(0, -1)).unwrap();
    let clean = Vec::<f32>::try_from(a2.flatten(0, -1)).unwrap();
    assert_eq!(mu.len(), clean.len());
    // Same seed, same nets: μ' is the same; the noise moves it by ≤ 0.05.
    for (m, c) in mu.iter().zip(&clean) {
        let d = (m - c).abs();
        assert!(d <= 0.05 + 1e-6 && d > 0.0, "{m} vs {c}");
    }
    // DDPG has one target critic.
    let ddpg = Learner::new(&TrainConfig { td3: false, ..cfg }, sdim, adim).unwrap();
    assert_eq!(ddpg.target_critics(&s2, &a2).len(), 1);
}

#[test]
fn warm_start_then_search_never_ends_below_the_clone() {
    use uavreg::learn::search::{SearchSettings, search};
    let s = scenario("tests/data/one-uav.toml");
    let cfg = small(TrainConfig {
        demo_episodes: 2,
        dagger_rounds: 1,
        bc_updates: 200,
        teachers: vec!["passive".into()],
        episodes: 0,
        ..TrainConfig::default()
    });
    let r = host::run(&s.config, &cfg, &AtomicBool::new(false), &mut |_| {}).unwrap();
    assert_eq!(r.stopped, "warm start only");
    assert!(
        !r.candidates.is_empty(),
        "every DAgger round is a candidate"
    );
    let norm = Normalization::for_scenario(&s.config);
    let start = &r.candidates[0].weights;
    let (start_sc, _) = host::greedy(&s.config, start, &norm, &cfg);
    let out = search(
        &s.config,
        &norm,
        &cfg.action_space(&s.config),
        start,
        &SearchSettings {
            generations: 20,
            directions: 4,
            sigma: 0.02,
            step: 0.5,
            top: 2,
            threads: 2,
            seed: 3,
            max_seconds: 0.0,
        },
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(out.start_score, start_sc);
    assert!(out.score >= start_sc);
    let (again, _) = host::greedy(&s.config, &out.weights, &norm, &cfg);
    assert_eq!(again, out.score, "the reported score is the weights' own");
}

#[test]
fn train_takes_a_drawn_day_and_refuses_a_held_out_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d");
    let run = |draw: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_uavreg"))
            .args([
                "train",
                "--scenario",
                "bringup/scenarios/static-n3.toml",
                "--out",
            ])
            .arg(&out)
            .args([
                "--draw",
                draw,
                "--paper",
                "--episodes",
                "2",
                "--workers",
                "1",
            ])
            .args([
                "--set",
                "hidden=[16,16]",
                "--set",
                "batch=16",
                "--set",
                "warmup=16",
            ])
            .output()
            .unwrap()
    };
    let held_out = run("1000000");
    assert!(!held_out.status.success());
    assert!(String::from_utf8_lossy(&held_out.stderr).contains("held-out"));
    let ok = run("3");
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let p = uavreg::policy::Policy::load(&out.with_extension("toml")).unwrap();
    assert!(
        p.meta.training.command.contains("--draw 3"),
        "{}",
        p.meta.training.command
    );
}

#[test]
fn our_adam_steps_as_libtorchs_adam() {
    // The learner's Adam (its moments where a checkpoint can save them)
    // against libtorch's own, with L2 weight decay, on the same net, data
    // and losses: the parameters agree after 50 steps.
    use tch::nn::{Module, OptimizerConfig};
    use tch::{Kind, Tensor, nn};
    use uavreg::learn::adam::Adam;
    let make = || {
        uavreg::learn::ddpg::seeded(5, || {
            let vs = nn::VarStore::new(tch::Device::Cpu);
            let net = nn::seq()
                .add(nn::linear(vs.root() / "a", 4, 16, Default::default()))
                .add_fn(|x| x.relu())
                .add(nn::linear(vs.root() / "b", 16, 2, Default::default()));
            (vs, net)
        })
    };
    let (vs1, net1) = make();
    let (vs2, net2) = make();
    let mut ours = Adam::new(&vs1, 3e-3, 1e-2);
    let mut theirs = nn::Adam {
        wd: 1e-2,
        ..Default::default()
    }
    .build(&vs2, 3e-3)
    .unwrap();
    let data: Vec<(Tensor, Tensor)> = uavreg::learn::ddpg::seeded(9, || {
        (0..50)
            .map(|_| {
                let f = (Kind::Float, tch::Device::Cpu);
                (Tensor::randn([32, 4], f), Tensor::randn([32, 2], f))
            })
            .collect()
    });
    for (x, y) in &data {
        ours.backward_step(&(net1.forward(x) - y).square().mean(Kind::Float));
        theirs.backward_step(&(net2.forward(x) - y).square().mean(Kind::Float));
    }
    let (a, b) = (vs1.variables(), vs2.variables());
    let mut worst = 0.0f64;
    for (name, t) in &a {
        let d = (t - &b[name]).abs().max().double_value(&[]);
        worst = worst.max(d);
    }
    assert!(worst < 1e-6, "largest difference {worst}");
    // And it did move them.
    let (v0, _) = make();
    let moved = (&a["a.weight"] - &v0.variables()["a.weight"])
        .abs()
        .max()
        .double_value(&[]);
    assert!(moved > 1e-3, "{moved}");
}

/// Plain TD3 on one-uav (noise per episode, so the schedule is checked too),
/// `episodes` in all, checkpointing into `plan` when given.
fn resumable(episodes: u64) -> TrainConfig {
    small(TrainConfig {
        algorithm: Algorithm::Ddpg,
        td3: true,
        episodes,
        max_minutes: 10.0,
        demo_episodes: 0,
        bc_updates: 0,
        noise_per_episode: true,
        noise_decay: 0.9,
        eval_every: 3,
        patience: 0,
        ..TrainConfig::default()
    })
}

#[test]
fn a_plain_run_resumed_from_its_checkpoint_ends_as_the_uninterrupted_one() {
    use uavreg::learn::checkpoint::{self, Plan};
    let s = scenario("tests/data/one-uav.toml");
    let stop = AtomicBool::new(false);
    let whole = host::run(&s.config, &resumable(9), &stop, &mut |_| {}).unwrap();
    assert_eq!(whole.log.len(), 9);
    // The same run stopped after 4 episodes, checkpointed, and resumed.
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("run.ckpt");
    let plan = Plan {
        dir: ckpt.clone(),
        every_s: 1e9,
        command: serde_json::json!({"note": "kept as given"}),
        scenario_sha256: "x".into(),
    };
    let first = host::run_with(
        &s.config,
        &resumable(4),
        &stop,
        &mut |_| {},
        Some(plan),
        None,
    )
    .unwrap();
    assert_eq!(first.log.len(), 4);
    let saved = checkpoint::read(&ckpt).unwrap();
    assert_eq!(saved.state.command["note"], "kept as given");
    assert_eq!(saved.state.book.log.len(), 4);
    let mut seen = Vec::new();
    let rest = host::run_with(
        &s.config,
        &resumable(9),
        &stop,
        &mut |e| seen.push(e.episode),
        None,
        Some(saved),
    )
    .unwrap();
    assert_eq!(seen, vec![5, 6, 7, 8, 9], "the episode count goes on");
    assert_eq!(rest.updates, whole.updates);
    assert_eq!(rest.steps, whole.steps);
    for (a, b) in rest.log.iter().zip(&whole.log) {
        assert_eq!(
            (a.reward, a.noise_variance, a.updates, a.test_score),
            (b.reward, b.noise_variance, b.updates, b.test_score),
            "episode {}",
            a.episode
        );
    }
    assert_eq!(rest.last, whole.last, "the same final actor, bit for bit");
    // Noise per episode: episode k (1-based) ran at 0.6 · 0.9^(k−1).
    for e in &whole.log {
        let want = 0.6 * 0.9f64.powi(e.episode as i32 - 1);
        assert!((e.noise_variance - want).abs() < 1e-12, "{e:?}");
    }
}

#[test]
fn a_checkpoint_that_does_not_fit_is_refused_in_one_line() {
    use uavreg::learn::checkpoint::{self, Plan};
    let s = scenario("tests/data/one-uav.toml");
    let stop = AtomicBool::new(false);
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("run.ckpt");
    let plan = Plan {
        dir: ckpt.clone(),
        every_s: 1e9,
        command: serde_json::Value::Null,
        scenario_sha256: "x".into(),
    };
    host::run_with(
        &s.config,
        &resumable(2),
        &stop,
        &mut |_| {},
        Some(plan),
        None,
    )
    .unwrap();
    // Other widths: the learner's tensors do not fit.
    let other = TrainConfig {
        hidden: vec![32, 32],
        ..resumable(4)
    };
    let e = host::run_with(
        &s.config,
        &other,
        &stop,
        &mut |_| {},
        None,
        Some(checkpoint::read(&ckpt).unwrap()),
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("checkpoint: ") && e.contains("shape"), "{e}");
    assert!(!e.contains('\n'), "{e}");
    // A truncated tensors file is an error naming it, not a panic.
    let t = ckpt.join("tensors.safetensors");
    let bytes = std::fs::read(&t).unwrap();
    std::fs::write(&t, &bytes[..bytes.len() / 2]).unwrap();
    let e = checkpoint::read(&ckpt).unwrap_err().to_string();
    assert!(e.contains("tensors.safetensors"), "{e}");
    std::fs::write(ckpt.join("state.json"), b"{").unwrap();
    let e = checkpoint::read(&ckpt).unwrap_err().to_string();
    assert!(e.contains("state.json"), "{e}");
}

#[test]
fn a_training_killed_at_a_random_episode_and_resumed_writes_the_same_policy() {
    // `uavreg train` (plain DDPG) checkpointing after every episode, killed
    // with SIGKILL once its checkpoint holds a random number of episodes,
    // then `train --resume`: the policy is the uninterrupted run's, byte
    // for byte, and so is its log but for the wall times.
    let dir = tempfile::tempdir().unwrap();
    let train = |out: &str| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_uavreg"));
        c.current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["train", "--scenario", "tests/data/one-uav.toml", "--out"])
            .arg(dir.path().join(out).join("p"))
            .args(["--algorithm", "ddpg", "--episodes", "40", "--seed", "2"])
            .args(["--checkpoint-minutes", "0.000001"]);
        for s in [
            "demo_episodes=0",
            "bc_updates=0",
            "search_generations=0",
            "hidden=[64, 64]",
            "batch=64",
            "warmup=64",
            "patience=0",
        ] {
            c.args(["--set", s]);
        }
        c
    };
    let whole = train("whole").output().unwrap();
    assert!(
        whole.status.success(),
        "{}",
        String::from_utf8_lossy(&whole.stderr)
    );
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as usize;
    let kill_at = 3 + nanos % 30;
    let mut child = train("cut")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let ckpt = dir.path().join("cut/p.ckpt");
    let episodes = || {
        let text = std::fs::read(ckpt.join("state.json")).ok()?;
        let v: serde_json::Value = serde_json::from_slice(&text).ok()?;
        v["book"]["log"].as_array().map(Vec::len)
    };
    let t0 = std::time::Instant::now();
    while episodes().unwrap_or(0) < kill_at && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let at = episodes().expect("a checkpoint");
    assert!(
        (kill_at..40).contains(&at),
        "killed at {at} of 40 (aimed at {kill_at})"
    );
    let resumed = std::process::Command::new(env!("CARGO_BIN_EXE_uavreg"))
        .args(["train", "--resume"])
        .arg(&ckpt)
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let bytes = |run: &str| std::fs::read(dir.path().join(run).join("p.safetensors")).unwrap();
    assert!(
        bytes("whole") == bytes("cut"),
        "resumed at episode {at}: another policy"
    );
    let log = |run: &str| -> Vec<String> {
        std::fs::read_to_string(dir.path().join(run).join("p.log.csv"))
            .unwrap()
            .lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f.remove(8); // elapsed_s
                f.join(",")
            })
            .collect()
    };
    assert_eq!(log("whole"), log("cut"), "resumed at episode {at}");
    // The resumed run's sidecar gives the command that started it.
    let sidecar = std::fs::read_to_string(dir.path().join("cut/p.toml")).unwrap();
    assert!(sidecar.contains("--episodes 40 --seed 2"), "{sidecar}");
    // Only where the run stops may change on resuming; anything else would
    // make another run, and is refused in one line.
    let refused = std::process::Command::new(env!("CARGO_BIN_EXE_uavreg"))
        .args(["train", "--resume"])
        .arg(&ckpt)
        .args(["--set", "gamma=0.5"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && err.contains("only --set max_minutes=M and --set patience=P"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn tune_with_an_rl_stage_trains_over_the_days_and_validation_decides() {
    // The RL stage: TD3 in the APC structure over 2 training days of
    // quit-n4, then no search; its log has a row per episode, its greedy
    // tests are ratios to the base, and the sidecar says what was kept.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_uavreg"))
        .args([
            "tune",
            "--scenario",
            "bringup/scenarios/quit-n4.toml",
            "--out",
        ])
        .arg(&out)
        .args([
            "--days",
            "2",
            "--validation-days",
            "2",
            "--generations",
            "0",
            "--hidden",
            "16,16",
            "--rl-episodes",
            "12",
            "--rl-set",
            "warmup=300",
            "--rl-set",
            "critic_warmup=100",
            "--rl-set",
            "eval_every=4",
            "--rl-set",
            "workers=2",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("RL stage, 12 episodes"), "{stdout}");
    let log = std::fs::read_to_string(out.with_extension("log.csv")).unwrap();
    let rows: Vec<&str> = log.lines().skip(1).collect();
    assert_eq!(rows.len(), 12);
    let tests: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.rsplit(',').next().filter(|s| !s.is_empty()))
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(tests.len(), 3, "{log}");
    // A ratio of SCs, not an SC: near 1 after 100 actor updates.
    assert!(tests.iter().all(|t| (0.5..1.5).contains(t)), "{tests:?}");
    let p = uavreg::policy::Policy::load(&out.with_extension("toml")).unwrap();
    let t = &p.meta.training;
    assert!(t.command.contains("--rl-episodes 12"), "{}", t.command);
    assert!(
        t.command.contains("--rl-set critic_warmup=100"),
        "{}",
        t.command
    );
    assert!(t.updates > 0);
    assert!(
        t.algorithm == "residual+family-td3-apc" || t.algorithm == "residual (training not kept)",
        "{}",
        t.algorithm
    );
    // The stage's pick is a policy of its own.
    let stage = uavreg::policy::Policy::load(&dir.path().join("r-rl.toml")).unwrap();
    assert!(
        stage.meta.training.algorithm.ends_with("(its RL stage)"),
        "{}",
        stage.meta.training.algorithm
    );
    assert_eq!(stage.meta.training.episodes, 12);
    let rl = t.hyperparameters["rl"].as_table().unwrap();
    assert_eq!(rl["td3"].as_bool(), Some(true));
    assert_eq!(rl["critic_warmup"].as_integer(), Some(100));
    // An unknown hyper-parameter is refused in one line.
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_uavreg"))
        .args([
            "tune",
            "--scenario",
            "bringup/scenarios/quit-n4.toml",
            "--out",
        ])
        .arg(dir.path().join("x"))
        .args(["--days", "2", "--rl-episodes", "2", "--rl-set", "nope=1"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("nope"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
