//! The quit scenario replayed end to end over DDS on loopback, in lockstep:
//! `uavreg ground-control` and `uavreg fleet-sim` as separate processes, as
//! a user starts them; the recording read back by PyPI `rosbags`; an
//! independent DDS (PyPI `cyclonedds`) talking to ground_control; start-up
//! refusals. Each test runs on its own DDS domain.

mod common;

use std::time::{Duration, Instant};

use serde_json::Value;
use uavreg::control::trained::PolicyController;
use uavreg::env::Env;
use uavreg::episode::run_episode;
use uavreg::policy::Policy;
use uavreg::ros::ground_control::decide::{Decider, DeciderConfig, Reading};
use uavreg::ros::msg::Time;
use uavreg::scenario::Scenario;

const SCENARIO: &str = "bringup/scenarios/quit-n5.toml";
const POLICY: &str = "policies/quit-n5.toml";

#[test]
fn quit_scenario_replayed_over_dds_equals_the_in_process_run() {
    let domain = common::unique_domain(0);
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("gc.json");
    let bag = dir.path().join("quit-run");
    let gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            POLICY,
            "--quiet",
            "--report-json",
            common::s(&report),
            "--ros-args",
            "-p",
            "use_sim_time:=true",
        ],
    )
    .spawn()
    .unwrap();
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            SCENARIO,
            "--record",
            common::s(&bag),
            "--compare",
            "passive",
            "--json",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let common::LoopEnd {
        ok,
        out,
        err,
        gc_ok,
        gc_err,
    } = common::end_loop(fleet, gc, Duration::from_secs(120));
    assert!(ok, "fleet-sim failed:\n{err}");
    assert!(gc_ok, "ground-control did not exit cleanly:\n{gc_err}");
    assert!(gc_err.is_empty() || !gc_err.contains("ERROR"), "{gc_err}");
    // One type on /clock: the nodes' own /clock readers (ros2-client's
    // spinner) are rosgraph_msgs/msg/Clock too, as on any ROS 2 graph.
    assert!(!err.contains("Inconsistent topic"), "{err}");
    let run: Value = serde_json::from_str(out.trim()).unwrap();

    // All 100 epochs, a command for every UAV in every epoch.
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served.len(), 101);
    let commands: Vec<usize> = serde_json::from_value(run["commands"].clone()).unwrap();
    assert_eq!(commands, vec![5; 100], "{err}");
    // UAV 1 quits.
    let changes = run["changes"].as_array().unwrap();
    assert!(
        changes
            .iter()
            .any(|c| c["uav"] == "uav1" && c["status"] == "quit"),
        "{changes:?}"
    );
    let quit_at = changes[0]["epoch"].as_u64().unwrap() as usize;
    // The survivors move before the quit: the positions at the quit epoch
    // are where the commands of the epoch before it took them, decided
    // before any quit could be seen (passive reaction's survivors are still
    // where they were three epochs earlier).
    let pos: Vec<Vec<[f64; 2]>> = serde_json::from_value(run["positions"].clone()).unwrap();
    let moved = (1..5).any(|k| {
        let a = pos[quit_at - 3][k];
        let b = pos[quit_at][k];
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() > 0.1
    });
    assert!(
        moved,
        "no UAV moved in the epochs before the quit at {quit_at}"
    );
    // The loop adds no error: the same served users as `uavreg eval` runs
    // in-process with the same policy.
    let s = Scenario::load(&common::file(SCENARIO)).unwrap();
    let policy = Policy::load(&common::file(POLICY)).unwrap();
    let mut env = Env::new(s.config.clone());
    let ep = run_episode(&mut env, &mut PolicyController::new(policy));
    assert_eq!(served, ep.served);
    // Beating passive reaction over the transition window.
    let gain = run["gain"].as_f64().unwrap();
    assert!(gain > 0.0, "transition gain {gain}");

    // ground_control decided every epoch on its states, not on timeouts.
    let rep: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(rep["timeouts"], 0);
    assert_eq!(rep["dropped"], 0);
    assert_eq!(rep["stopped_by"], "SIGINT");
    assert!(rep["decisions"].as_u64().unwrap() >= 100);

    // The recording, read back by rosbags: every topic, every message.
    let py = std::process::Command::new(common::ros_python())
        .arg(common::file("tests/py/bag_check.py"))
        .arg(&bag)
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    let b: Value = serde_json::from_slice(&py.stdout).unwrap();
    let topics = b["topics"].as_object().unwrap();
    assert_eq!(topics.len(), 1 + 5 * 4 + 3, "{topics:?}");
    for k in 1..=5 {
        for (leaf, ty, n) in [
            ("pose", "geometry_msgs/msg/PoseStamped", 101),
            ("battery", "sensor_msgs/msg/BatteryState", 101),
            ("altitude", "std_msgs/msg/Float64", 101),
            ("cmd", "uavreg_msgs/msg/MoveCommand", 100),
        ] {
            let t = &topics[&format!("/uav{k}/{leaf}")];
            assert_eq!(t["type"], ty);
            assert_eq!(t["count"], n, "/uav{k}/{leaf}");
        }
    }
    assert_eq!(topics["/clock"]["type"], "rosgraph_msgs/msg/Clock");
    assert_eq!(topics["/fleet/status"]["count"], 101);
    assert_eq!(topics["/users"]["type"], "geometry_msgs/msg/PoseArray");
    assert_eq!(topics["/users"]["count"], 101);
    assert_eq!(b["decoded"], b["message_count"]);
    // The markers: every UAV's body, label, disk and track, and the users,
    // coloured by the UAV serving them: as many as the status says served.
    assert_eq!(
        topics["/fleet/markers"]["type"],
        "visualization_msgs/msg/MarkerArray"
    );
    let markers = b["markers"].as_array().unwrap();
    assert_eq!(markers.len(), 101);
    for (t, m) in markers.iter().enumerate() {
        assert_eq!(m["count"], 5 * 4 + 1);
        assert_eq!(
            m["ns"],
            serde_json::json!(["coverage", "labels", "tracks", "uavs", "users"])
        );
        assert_eq!(m["frame"], "map");
        assert_eq!(
            m["served"].as_u64().unwrap() as usize,
            served[t],
            "epoch {t}"
        );
    }
    // Drawn from the recording by our own report code.
    let svg = bag.parent().unwrap().join("markers.svg");
    let draw = common::uavreg(
        0,
        &[
            "bag",
            "draw",
            common::s(&bag),
            "--epoch",
            "30",
            "--out",
            common::s(&svg),
        ],
    )
    .output()
    .unwrap();
    assert!(
        draw.status.success(),
        "{}",
        String::from_utf8_lossy(&draw.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    for k in 1..=5 {
        assert!(text.contains(&format!("uav{k} (")), "uav{k} labelled");
    }
    assert_eq!(
        text.matches("<circle").count(),
        100 + 2 * 5 + 4,
        "users, UAVs, 4 disks"
    );
    let bag_served: Vec<usize> = b["status"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["served"].as_u64().unwrap() as usize)
        .collect();
    assert_eq!(bag_served, served);
    let cmd1 = b["cmds"]["uav1"].as_array().unwrap();
    assert_eq!(cmd1.len(), 100);
    assert!(
        cmd1.iter()
            .enumerate()
            .all(|(t, c)| c[0].as_u64() == Some(t as u64))
    );
}

/// A drawn day of `scenario`'s family over DDS, with the shipped residual
/// policy reading `/users`: the same served users every epoch as the
/// in-process run of that day (`uavreg eval --draw`).
fn drawn_day_over_dds(domain: u16, scenario: &str, policy: &str, draw: u64) {
    let gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            policy,
            "--use-sim-time",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let d = draw.to_string();
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            scenario,
            "--draw",
            &d,
            "--json",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let end = common::end_loop(fleet, gc, Duration::from_secs(120));
    assert!(end.ok, "fleet-sim failed:\n{}", end.err);
    assert!(end.gc_ok, "ground-control:\n{}", end.gc_err);
    assert!(!end.gc_err.contains("no users heard"), "{}", end.gc_err);
    let run: Value = serde_json::from_str(end.out.trim()).unwrap();
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    let commands: Vec<usize> = serde_json::from_value(run["commands"].clone()).unwrap();
    let n = Policy::load(&common::file(policy))
        .unwrap()
        .meta
        .scenario
        .uavs;
    assert_eq!(commands, vec![n; 100], "{}", end.err);
    let day = Scenario::load(&common::file(scenario))
        .unwrap()
        .drawn(draw)
        .unwrap();
    let p = Policy::load(&common::file(policy)).unwrap();
    assert!(
        p.meta.residual.is_some(),
        "the shipped policy reads the users"
    );
    let mut env = Env::new(day.config.clone());
    let ep = run_episode(&mut env, &mut PolicyController::new(p));
    assert_eq!(served, ep.served, "draw {draw} of {scenario}");
}

#[test]
fn the_guard_over_dds_takes_over_as_in_process() {
    // The blind quit-n5 policy of before the families, on a day whose low
    // battery is on another UAV: ground_control's guard hands the fleet to
    // passive reaction, epoch for epoch as `eval --guard` does.
    let domain = common::unique_domain(17);
    let blind = "tests/data/blind-quit-n5.toml";
    let gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            blind,
            "--use-sim-time",
            "--guard",
        ],
    )
    .spawn()
    .unwrap();
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            SCENARIO,
            "--draw",
            "1000003",
            "--json",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let end = common::end_loop(fleet, gc, Duration::from_secs(120));
    assert!(end.ok, "fleet-sim failed:\n{}", end.err);
    let run: Value = serde_json::from_str(end.out.trim()).unwrap();
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    let day = Scenario::load(&common::file(SCENARIO))
        .unwrap()
        .drawn(1_000_003)
        .unwrap();
    let p = Policy::load(&common::file(blind)).unwrap();
    let mut g = uavreg::control::guard::Guarded::new(
        PolicyController::new(p),
        uavreg::control::guard::GuardConfig::default(),
    );
    let mut env = Env::new(day.config.clone());
    let ep = run_episode(&mut env, &mut g);
    assert_eq!(served, ep.served);
    let first = g.switches()[0].epoch;
    assert!(
        end.gc_err.contains(&format!(
            "epoch {first}: the guard hands the fleet to passive reaction"
        )),
        "{}",
        end.gc_err
    );
}

#[test]
fn nodes_stopped_and_continued_hear_again() {
    // SIGSTOP then SIGCONT (Ctrl-Z then `fg`) of ground_control as it
    // waits, then of fleet_sim as it starts: each DDS event loop's poll
    // returns EINTR, which must not end it; the run then ends normally with
    // the in-process score.
    let domain = common::unique_domain(18);
    let stop_and_continue = |child: &std::process::Child| {
        std::thread::sleep(Duration::from_millis(300));
        common::signal(child, 19); // SIGSTOP
        std::thread::sleep(Duration::from_millis(700));
        common::signal(child, 18); // SIGCONT
    };
    let gc = common::quit_n5_control(domain, &["--use-sim-time"])
        .spawn()
        .unwrap();
    stop_and_continue(&gc);
    let fleet = common::uavreg(
        domain,
        &["fleet-sim", "--scenario", SCENARIO, "--json", "--quiet"],
    )
    .spawn()
    .unwrap();
    stop_and_continue(&fleet);
    let end = common::end_loop(fleet, gc, Duration::from_secs(120));
    assert!(end.ok, "fleet-sim failed:\n{}", end.err);
    assert!(!end.err.contains("poll failed"), "{}", end.err);
    assert!(!end.gc_err.contains("poll failed"), "{}", end.gc_err);
    let run: Value = serde_json::from_str(end.out.trim()).unwrap();
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    let s = Scenario::load(&common::file(SCENARIO)).unwrap();
    let policy = Policy::load(&common::file(POLICY)).unwrap();
    let mut env = Env::new(s.config.clone());
    let ep = run_episode(&mut env, &mut PolicyController::new(policy));
    assert_eq!(served, ep.served);
}

#[test]
fn a_drawn_quit_day_over_dds_scores_as_eval_draw() {
    drawn_day_over_dds(common::unique_domain(15), SCENARIO, POLICY, 1_000_003);
}

#[test]
fn a_drawn_join_day_and_a_moving_day_over_dds_score_as_eval_draw() {
    let domain = common::unique_domain(16);
    drawn_day_over_dds(
        domain,
        "bringup/scenarios/join-n4.toml",
        "policies/join-n4.toml",
        1_000_001,
    );
    // The forecasting base reads each user's hot spot from its place in
    // `/users`: over DDS it forecasts the day as in-process.
    drawn_day_over_dds(
        domain,
        "bringup/scenarios/dyn-n4.toml",
        "policies/dyn-n4.toml",
        1_000_004,
    );
}

#[test]
fn chain_scenario_replayed_over_dds_with_a_schedule_equals_the_in_process_run() {
    let domain = common::unique_domain(6);
    let schedule = "policies/chain-n5.schedule.toml";
    let gc = common::uavreg(
        domain,
        &["ground-control", "--schedule", schedule, "--use-sim-time"],
    )
    .spawn()
    .unwrap();
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            "bringup/scenarios/chain-n5.toml",
            "--json",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let common::LoopEnd {
        ok,
        out,
        err,
        gc_ok,
        gc_err,
    } = common::end_loop(fleet, gc, Duration::from_secs(120));
    assert!(ok, "fleet-sim failed:\n{err}");
    assert!(gc_ok, "ground-control did not exit cleanly:\n{gc_err}");
    let run: Value = serde_json::from_str(out.trim()).unwrap();
    // One command per UAV per epoch across the stage switches.
    let commands: Vec<usize> = serde_json::from_value(run["commands"].clone()).unwrap();
    assert_eq!(commands, vec![6; 100], "{err}");
    // Epoch by epoch the same served users as the in-process eval.
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    let s = uavreg::policy::Schedule::load(&common::file(schedule)).unwrap();
    let scenario = Scenario::load(&s.scenario).unwrap();
    let names = uavreg::env::default_names(6);
    let mut c = uavreg::control::schedule::ScheduleController::new(&s, names);
    let mut env = Env::new(scenario.config.clone());
    let ep = run_episode(&mut env, &mut c);
    assert_eq!(served, ep.served);
    // Each switch is logged (/rosout and stderr) at the epoch eval switches.
    for w in &c.runner().switches()[1..] {
        let line = format!("epoch {}: schedule stage {} (", w.epoch, w.stage + 1);
        assert!(gc_err.contains(&line), "no `{line}` in:\n{gc_err}");
    }
}

#[test]
fn remaps_and_a_params_file_are_applied_to_every_topic() {
    let domain = common::unique_domain(7);
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("gc.yaml");
    std::fs::write(
        &params,
        format!(
            "/ground_control:\n  ros__parameters:\n    policy: {POLICY}\n    use_sim_time: true\n    qos_overrides:\n      /clock:\n        subscription:\n          depth: 1\n"
        ),
    )
    .unwrap();
    // UAV 1's pose and the fleet status travel on a bridge's names, on both
    // sides; nothing reaches the defaults.
    let remaps = [
        "-r",
        "uav1/pose:=/bridge/uav1_pose",
        "-r",
        "fleet/status:=/bridge/status",
    ];
    let mut gc_args = vec![
        "ground-control",
        "--ros-args",
        "--params-file",
        common::s(&params),
    ];
    gc_args.extend(remaps);
    let gc = common::uavreg(domain, &gc_args).spawn().unwrap();
    let bag = dir.path().join("remapped");
    let mut fs_args = vec![
        "fleet-sim",
        "--scenario",
        SCENARIO,
        "--json",
        "--quiet",
        "--record",
        common::s(&bag),
        "--ros-args",
    ];
    fs_args.extend(remaps);
    let fleet = common::uavreg(domain, &fs_args).spawn().unwrap();
    let common::LoopEnd {
        ok,
        out,
        err,
        gc_ok,
        gc_err,
    } = common::end_loop(fleet, gc, Duration::from_secs(120));
    assert!(ok, "fleet-sim failed:\n{err}");
    assert!(gc_ok, "ground-control:\n{gc_err}");
    assert!(
        gc_err.contains("qos_overrides./clock.subscription.depth"),
        "{gc_err}"
    );
    let run: Value = serde_json::from_str(out.trim()).unwrap();
    let commands: Vec<usize> = serde_json::from_value(run["commands"].clone()).unwrap();
    assert_eq!(commands, vec![5; 100], "{err}");
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    let s = Scenario::load(&common::file(SCENARIO)).unwrap();
    let policy = Policy::load(&common::file(POLICY)).unwrap();
    let mut env = Env::new(s.config.clone());
    let ep = run_episode(&mut env, &mut PolicyController::new(policy));
    assert_eq!(served, ep.served);
    // fleet_sim published (and recorded) on the remapped names.
    let meta = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
    assert!(meta.contains("name: /bridge/uav1_pose"), "{meta}");
    assert!(meta.contains("name: /bridge/status"), "{meta}");
    assert!(!meta.contains("name: /uav1/pose"), "{meta}");
}

#[test]
fn a_recording_cut_by_kill_9_is_read_back_after_a_repair() {
    let domain = common::unique_domain(8);
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("killed");
    // Real time with 0.1 s epochs and no controller: the run is still going
    // when it is killed.
    let fast = common::quit_n5_with(dir.path(), "fast.toml", FAST);
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            common::s(&fast),
            "--lockstep",
            "false",
            "--record",
            common::s(&bag),
            "--wait-for-control",
            "0",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    common::signal(&fleet, 9);
    let (ok, _, _) = common::finish(fleet, Duration::from_secs(10));
    assert!(!ok, "fleet-sim was killed");
    // The metadata is there from the start; the MCAP file has no end.
    assert!(bag.join("metadata.yaml").exists());
    let out = common::uavreg(domain, &["bag", "repair", common::s(&bag)])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("the cut end was dropped"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let py = std::process::Command::new(common::ros_python())
        .arg(common::file("tests/py/bag_check.py"))
        .arg(&bag)
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    let b: Value = serde_json::from_slice(&py.stdout).unwrap();
    assert_eq!(b["decoded"], b["message_count"]);
    // Whole epochs only: as many statuses as poses of every UAV, in order.
    let status = b["status"].as_array().unwrap();
    assert!(status.len() >= 5, "{} epochs kept", status.len());
    for k in 1..=5 {
        assert_eq!(
            b["topics"][format!("/uav{k}/pose")]["count"].as_u64(),
            Some(status.len() as u64)
        );
    }
    assert!(
        status
            .iter()
            .enumerate()
            .all(|(t, s)| s["epoch"].as_u64() == Some(t as u64))
    );
}

fn peer_state(x: &str, y: f64, pct: f64) -> Value {
    serde_json::json!({"x": x, "y": y, "z": 300.0, "percentage": pct, "altitude": 300.0})
}

/// Good states for the five UAVs of quit-n5, UAV 1 low on battery.
fn five_states() -> Vec<Value> {
    vec![
        peer_state("200", 300.0, 0.175),
        peer_state("500", 500.0, 1.0),
        peer_state("700", 200.0, 1.0),
        peer_state("300", 700.0, 1.0),
        peer_state("800", 800.0, 1.0),
    ]
}

/// Runs the independent Cyclone DDS peer (`tests/py/dds_peer.py`) on
/// `domain` with `plan`; its exit and, when it wrote one, what it saw.
fn run_peer(domain: u16, plan: &Value) -> (std::process::Output, Option<Value>) {
    let dir = tempfile::tempdir().unwrap();
    let plan_path = dir.path().join("plan.json");
    let out_path = dir.path().join("out.json");
    std::fs::write(&plan_path, plan.to_string()).unwrap();
    let py = std::process::Command::new(common::ros_python())
        .arg(common::file("tests/py/dds_peer.py"))
        .arg(&plan_path)
        .arg(&out_path)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .output()
        .unwrap();
    let got = std::fs::read_to_string(&out_path)
        .ok()
        .map(|t| serde_json::from_str(&t).unwrap());
    (py, got)
}

/// quit-n5 with 0.1 s epochs, for runs on the wall clock.
const FAST: &str = "slot_s = 0.1\nmax_move_time_s = 0.09\nspeed_kmh = 5000.0\n";

#[test]
fn an_independent_dds_sees_our_commands_and_its_states_drive_them() {
    let domain = common::unique_domain(1);
    let gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            common::BLIND_QUIT_N5,
            "--decision-timeout",
            "1.0",
        ],
    )
    .spawn()
    .unwrap();
    // Epoch 0, then epoch 1 with UAV 2 and 5 elsewhere and UAV 1's pose NaN.
    let e0 = five_states();
    let mut e1 = e0.clone();
    e1[0] = peer_state("nan", 300.0, 0.17);
    e1[1] = peer_state("100", 100.0, 0.9);
    e1[4] = peer_state("990", 990.0, 1.0);
    let plan = serde_json::json!({
        "uavs": ["uav1", "uav2", "uav3", "uav4", "uav5"],
        "timeout": 30,
        "epochs": [{"epoch": 0, "states": e0}, {"epoch": 1, "states": e1}],
    });
    let (py, got) = run_peer(domain, &plan);
    common::signal(&gc, 15); // SIGTERM: a clean shutdown too
    let (gc_ok, _, gc_err) = common::finish(gc, Duration::from_secs(20));
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    assert!(gc_ok, "{gc_err}");
    assert!(gc_err.contains("stopped (SIGTERM)"), "{gc_err}");
    let got = got.expect("the peer wrote what it saw");
    assert_eq!(
        got["matched"], true,
        "cyclonedds never matched ground_control"
    );
    assert_eq!(got["type"], "uavreg_msgs::msg::dds_::MoveCommand_");

    // What ground_control must have sent: the same logic in-process.
    let policy = Policy::load(&common::file(common::BLIND_QUIT_N5)).unwrap();
    let mut d = Decider::new(
        DeciderConfig::defaults((1..=5).map(|k| format!("uav{k}")).collect()),
        PolicyController::new(policy),
    )
    .unwrap();
    let mut want = Vec::new();
    for (t, states) in [
        (0u32, &plan["epochs"][0]["states"]),
        (1, &plan["epochs"][1]["states"]),
    ] {
        let stamp = Some(Time::from_secs(f64::from(t) * 10.0));
        for (k, s) in states.as_array().unwrap().iter().enumerate() {
            let x: f64 = s["x"].as_str().unwrap().parse().unwrap();
            let pct = s["percentage"].as_f64().unwrap() as f32;
            let _ = d.ingest(
                k,
                stamp,
                Reading::Pose {
                    x,
                    y: s["y"].as_f64().unwrap(),
                    z: 300.0,
                },
            );
            d.ingest(k, stamp, Reading::Battery { percentage: pct })
                .unwrap();
            d.ingest(k, None, Reading::Altitude { metres: 300.0 })
                .unwrap();
        }
        want.push(d.decide(t).unwrap());
    }
    for k in 0..5 {
        let cmds = got["cmds"][format!("uav{}", k + 1)].as_array().unwrap();
        assert_eq!(cmds.len(), 2, "uav{}: {cmds:?}", k + 1);
        for (t, c) in cmds.iter().enumerate() {
            let w = &want[t].commands[k];
            assert_eq!(c[0].as_u64(), Some(t as u64));
            // (1e-12: serde_json's float parsing may be one ulp off)
            let (dir, dist) = (c[1].as_f64().unwrap(), c[2].as_f64().unwrap());
            assert!(
                (dir - w.direction).abs() < 1e-12,
                "uav{} epoch {t}: {dir} vs {}",
                k + 1,
                w.direction
            );
            assert!(
                (dist - w.distance).abs() < 1e-9,
                "uav{} epoch {t}: {dist} vs {}",
                k + 1,
                w.distance
            );
            assert_eq!(c[3].as_u64(), Some(10 * t as u64), "stamp = start of epoch");
            assert_eq!(c[4], "map");
        }
    }
    // Its states changed the commands (UAVs 2 and 5 were moved).
    assert_ne!(want[0].commands[1], want[1].commands[1]);
    let differs = (0..5).any(|k| {
        got["cmds"][format!("uav{}", k + 1)][0][1] != got["cmds"][format!("uav{}", k + 1)][1][1]
            || got["cmds"][format!("uav{}", k + 1)][0][2]
                != got["cmds"][format!("uav{}", k + 1)][1][2]
    });
    assert!(differs);
    // The NaN pose was dropped with a warning, on stderr and on /rosout.
    assert!(gc_err.contains("dropped uav1/pose"), "{gc_err}");
    let rosout = got["rosout"].as_array().unwrap();
    assert!(
        rosout.iter().any(|m| m["level"] == 30
            && m["name"] == "ground_control"
            && m["msg"].as_str().unwrap().contains("dropped uav1/pose")),
        "{rosout:?}"
    );
}

#[test]
fn a_bad_or_mismatched_policy_stops_ground_control_in_one_line() {
    let domain = common::unique_domain(2);
    let dir = tempfile::tempdir().unwrap();
    let corrupt = dir.path().join("bad.toml");
    std::fs::write(&corrupt, "format = \"uavreg-policy/1\"\nname = [\n").unwrap();
    let weights_gone = dir.path().join("gone.toml");
    let text = std::fs::read_to_string(common::file(POLICY)).unwrap();
    std::fs::write(&weights_gone, text).unwrap(); // its .safetensors is not beside it
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--policy", common::s(&corrupt)],
            "not a policy sidecar",
        ),
        (vec!["--policy", common::s(&weights_gone)], "cannot read"),
        (vec!["--policy", "policies/none.toml"], "cannot read"),
        (
            vec!["--policy", POLICY, "--uavs", "uav1,uav2"],
            "drives 5 UAVs but the fleet has 2",
        ),
        (
            vec!["--policy", POLICY, "--ros-args", "-p", "uavs:=[a, b, c]"],
            "drives 5 UAVs but the fleet has 3",
        ),
        (
            vec!["--policy", POLICY, "--ros-args", "-p", "bogus:=1"],
            "unknown parameter",
        ),
        (vec!["--ros-args", "-p", "stale_after:=2"], "needs --policy"),
    ];
    for (args, want) in cases {
        let mut all = vec!["ground-control"];
        all.extend(args.iter());
        let child = common::uavreg(domain, &all).spawn().unwrap();
        let (ok, _, err) = common::finish(child, Duration::from_secs(20));
        assert!(!ok, "{args:?} was accepted");
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{args:?}: {err}");
        assert!(lines[0].contains(want), "{args:?}: {err}");
    }
}

#[test]
fn a_best_effort_bridge_drives_ground_control_and_future_stamps_are_dropped() {
    // The state subscriptions are best effort, so a best-effort writer
    // (rclcpp's SensorDataQoS) matches them with no parameter.
    let domain = common::unique_domain(9);
    let gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            common::BLIND_QUIT_N5,
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let e0 = five_states();
    // Then a state stamped far ahead of the clock, as a forger would: it
    // is dropped, not decided (the run would jump to that epoch).
    let plan = serde_json::json!({
        "uavs": ["uav1", "uav2", "uav3", "uav4", "uav5"],
        "timeout": 8,
        "best_effort": true,
        "epochs": [{"epoch": 0, "states": e0}, {"epoch": 200_000_000, "states": e0}],
    });
    let (py, got) = run_peer(domain, &plan);
    common::signal(&gc, 2);
    let (gc_ok, _, gc_err) = common::finish(gc, Duration::from_secs(20));
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    assert!(gc_ok, "{gc_err}");
    let got = got.expect("the peer wrote what it saw");
    for k in 1..=5 {
        let cmds = got["cmds"][format!("uav{k}")].as_array().unwrap();
        assert_eq!(cmds[0][0], 0, "uav{k}: {cmds:?}\n{gc_err}");
        // (An unstamped altitude still opens the next epoch, decided on the
        // timeout; the forged epoch never is.)
        assert!(
            cmds.iter().all(|c| c[0].as_u64().unwrap() < 10),
            "uav{k}: {cmds:?}"
        );
    }
    assert!(gc_err.contains("stamped in epoch 200000000"), "{gc_err}");
}

#[test]
fn a_second_ground_control_is_ignored_and_reported() {
    // Two ground_controls with different policies on one domain: the run
    // takes one controller's commands only, and says so. The other one
    // serves the shipped quit-n5 policy with a random correction (every
    // shipped policy here is its base, the observed planner, and would make
    // the shipped one's moves); both read the users, so both command the
    // same epochs.
    let domain = common::unique_domain(10);
    let dir = tempfile::tempdir().unwrap();
    let shipped = Policy::load(&common::file(POLICY)).unwrap();
    let mut meta = shipped.meta.clone();
    meta.name = "other".into();
    meta.weights = "other.safetensors".into();
    let mut dims = vec![meta.state_dim()];
    dims.extend(&meta.actor.hidden);
    dims.push(meta.scenario.action_dim);
    let other_path = dir.path().join("other.toml");
    Policy::save(
        &other_path,
        &meta,
        &common::xorshift_weights(&dims, 0x2545_F491, 1.0),
    )
    .unwrap();
    let other = common::s(&other_path);
    let spawn = |policy: &str| {
        common::uavreg(
            domain,
            &[
                "ground-control",
                "--policy",
                policy,
                "--use-sim-time",
                "--quiet",
            ],
        )
        .spawn()
        .unwrap()
    };
    let (a, b) = (spawn(POLICY), spawn(other));
    std::thread::sleep(Duration::from_millis(500));
    let fleet = common::uavreg(
        domain,
        &["fleet-sim", "--scenario", SCENARIO, "--json", "--quiet"],
    )
    .spawn()
    .unwrap();
    let (ok, out, err) = common::finish(fleet, Duration::from_secs(120));
    common::signal(&a, 2);
    common::signal(&b, 2);
    let (a_end, b_end) = (
        common::finish(a, Duration::from_secs(20)),
        common::finish(b, Duration::from_secs(20)),
    );
    assert!(ok, "fleet-sim failed:\n{err}");
    assert!(err.contains("this run is bound to the controller"), "{err}");
    // The one whose commands were ignored is told so, by the fleet's
    // /diagnostics; the other is not.
    let told = |e: &str| e.contains("is bound to another controller");
    assert!(
        told(&a_end.2) != told(&b_end.2),
        "not exactly one ground_control was told it lost:\n{}\n--\n{}",
        a_end.2,
        b_end.2
    );
    let run: Value = serde_json::from_str(out.trim()).unwrap();
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    let s = Scenario::load(&common::file(SCENARIO)).unwrap();
    let mut env = Env::new(s.config.clone());
    let alone: Vec<Vec<usize>> = [POLICY, other]
        .iter()
        .map(|p| {
            let policy = Policy::load(&common::file(p)).unwrap();
            run_episode(&mut env, &mut PolicyController::new(policy)).served
        })
        .collect();
    assert_ne!(alone[0], alone[1]);
    assert!(alone.contains(&served), "the run mixed both controllers");
}

#[test]
fn a_second_fleet_sim_on_the_domain_stops_in_one_line() {
    let domain = common::unique_domain(12);
    let dir = tempfile::tempdir().unwrap();
    let fast = common::quit_n5_with(dir.path(), "fast.toml", FAST);
    let fleet = |wait: &str| {
        common::uavreg(
            domain,
            &[
                "fleet-sim",
                "--scenario",
                common::s(&fast),
                "--lockstep",
                "false",
                "--wait-for-control",
                wait,
                "--quiet",
            ],
        )
        .spawn()
        .unwrap()
    };
    let first = fleet("0");
    std::thread::sleep(Duration::from_millis(1000));
    let second = fleet("2");
    let (ok, _, err) = common::finish(second, Duration::from_secs(30));
    common::signal(&first, 2);
    let (first_ok, _, first_err) = common::finish(first, Duration::from_secs(20));
    assert!(!ok, "the second fleet_sim ran: {err}");
    assert!(
        err.contains("already publishes /fleet/status on this domain: this newer one stops"),
        "{err}"
    );
    assert!(
        first_ok,
        "the first fleet_sim did not keep going: {first_err}"
    );
}

#[test]
fn fleet_sim_stops_soon_after_its_controller_is_killed() {
    let domain = common::unique_domain(13);
    let dir = tempfile::tempdir().unwrap();
    let long = common::quit_n5_with(dir.path(), "long.toml", "horizon = 5000\n");
    let gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            POLICY,
            "--use-sim-time",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let mut fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            common::s(&long),
            "--command-timeout",
            "0.5",
        ],
    )
    .spawn()
    .unwrap();
    // Killed once the run is bound to it (fleet_sim says so at info level):
    // before that, a killed controller that DDS still lists is one fleet_sim
    // waits for.
    let (tx, lines) = std::sync::mpsc::channel::<String>();
    let stderr = fleet.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        for line in std::io::BufRead::lines(std::io::BufReader::new(stderr)).map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let mut err = String::new();
    let bound = loop {
        match lines.recv_timeout(Duration::from_secs(60)) {
            Ok(l) => {
                err.push_str(&l);
                err.push('\n');
                if l.contains("bound to the controller") {
                    break true;
                }
            }
            Err(_) => break false,
        }
    };
    assert!(bound, "fleet_sim never bound a controller: {err}");
    common::signal(&gc, 9);
    let t0 = Instant::now();
    let (ok, _, _) = common::finish(fleet, Duration::from_secs(30));
    let _ = common::finish(gc, Duration::from_secs(5));
    reader.join().unwrap();
    err.extend(lines.try_iter().map(|l| l + "\n"));
    assert!(!ok, "fleet_sim ran on: {err}");
    assert!(err.contains("it is gone; stopping"), "{err}");
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "{:?} to notice",
        t0.elapsed()
    );
}

#[test]
fn an_enforced_security_strategy_is_refused_not_ignored() {
    for node in [
        vec!["ground-control", "--policy", POLICY],
        vec!["fleet-sim", "--scenario", SCENARIO],
    ] {
        let out = common::uavreg(common::unique_domain(11), &node)
            .env("ROS_SECURITY_ENABLE", "true")
            .env("ROS_SECURITY_STRATEGY", "Enforce")
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{node:?} started: {e}");
        assert!(e.contains("refusing to start unsecured"), "{e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
    }
}

#[test]
fn ground_control_refuses_a_fleet_whose_constants_do_not_fit() {
    // quit-n5 with a shorter d_max and another slot: /fleet/constants tells
    // ground_control before any epoch is decided.
    let domain = common::unique_domain(19);
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(common::file(SCENARIO)).unwrap();
    let scenario = dir.path().join("short.toml");
    std::fs::write(
        &scenario,
        text.replacen(
            "[[uavs]]",
            "[params]\nd_max = 0.5\nslot_s = 12.0\n\n[[uavs]]",
            1,
        ),
    )
    .unwrap();
    let gc = common::uavreg(domain, &["ground-control", "--policy", POLICY, "--quiet"])
        .spawn()
        .unwrap();
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            common::s(&scenario),
            "--command-timeout",
            "0.05",
            "--wait-for-control",
            "10",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let (ok, _, err) = common::finish(gc, Duration::from_secs(30));
    let _ = common::finish(fleet, Duration::from_secs(30));
    assert!(
        !ok,
        "ground_control kept running on a fleet that does not fit"
    );
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.contains("the fleet's constants do not fit: epoch period T (s) 12 (ours 10)")
            && last.contains("d_max 0.5 (the policy moves up to 1)"),
        "{err}"
    );
}

#[test]
fn ground_control_stops_when_the_fleet_is_not_the_policys() {
    let domain = common::unique_domain(3);
    // A 4-UAV fleet under a 5-UAV policy: the first /fleet/status tells.
    let gc = common::uavreg(domain, &["ground-control", "--policy", POLICY, "--quiet"])
        .spawn()
        .unwrap();
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            "bringup/scenarios/quit-n4.toml",
            "--command-timeout",
            "0.05",
            "--wait-for-control",
            "10",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let (ok, _, err) = common::finish(gc, Duration::from_secs(30));
    // Its controller gone, lockstep fleet_sim stops with one line.
    let (fleet_ok, _, fleet_err) = common::finish(fleet, Duration::from_secs(30));
    assert!(
        !fleet_ok,
        "fleet_sim kept running without a controller:\n{fleet_err}\nground_control:\n{err}"
    );
    assert!(
        fleet_err
            .lines()
            .last()
            .is_some_and(|l| l.contains("no controller publishes on any /uavK/cmd any more")),
        "{fleet_err}"
    );
    assert!(!ok, "ground_control kept running on a mismatched fleet");
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.contains("the fleet reports UAVs [uav1, uav2, uav3, uav4] but the policy drives"),
        "{err}"
    );
}

#[test]
fn real_time_mode_steps_on_the_wall_clock() {
    // quit-n5 with 0.25 s epochs and 8 of them, so that real time is quick;
    // a blind policy, as a residual one's first static-optimum search (about
    // 0.4 s) takes longer than such an epoch.
    let domain = common::unique_domain(4);
    let dir = tempfile::tempdir().unwrap();
    let fast = common::quit_n5_with(
        dir.path(),
        "fast.toml",
        "slot_s = 0.25\nmax_move_time_s = 0.225\nspeed_kmh = 2000.0\nhorizon = 8\n",
    );
    let gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            common::BLIND_QUIT_N5,
            "--epoch-period",
            "0.25",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    std::thread::sleep(Duration::from_millis(500)); // real time does not wait for it
    let t0 = Instant::now();
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            common::s(&fast),
            "--lockstep",
            "false",
            "--json",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let (ok, out, err) = common::finish(fleet, Duration::from_secs(60));
    let wall = t0.elapsed().as_secs_f64();
    common::signal(&gc, 2);
    let (gc_ok, _, gc_err) = common::finish(gc, Duration::from_secs(20));
    assert!(ok, "{err}");
    assert!(gc_ok, "{gc_err}");
    let run: Value = serde_json::from_str(out.trim()).unwrap();
    let commands: Vec<usize> = serde_json::from_value(run["commands"].clone()).unwrap();
    assert_eq!(commands.len(), 8);
    assert!(commands.iter().all(|&c| c == 5), "{commands:?}\n{err}");
    assert!(
        wall >= 8.0 * 0.25,
        "stepped faster than real time: {wall} s"
    );
}

#[test]
fn one_ground_control_serves_two_runs_in_a_row() {
    // A restarted simulation starts again at epoch 0 from a new
    // /fleet/status writer: ground_control starts over at once (its epoch-0
    // states, held back until then, are the new run's first) instead of
    // waiting for epoch 101.
    let domain = common::unique_domain(5);
    let gc = common::uavreg(domain, &["ground-control", "--policy", POLICY, "--quiet"])
        .spawn()
        .unwrap();
    for run in 0..2 {
        let fleet = common::uavreg(
            domain,
            &["fleet-sim", "--scenario", SCENARIO, "--json", "--quiet"],
        )
        .spawn()
        .unwrap();
        let (ok, out, err) = common::finish(fleet, Duration::from_secs(120));
        assert!(ok, "run {run}: {err}");
        let v: Value = serde_json::from_str(out.trim()).unwrap();
        let commands: Vec<usize> = serde_json::from_value(v["commands"].clone()).unwrap();
        if commands != vec![5; 100] {
            // ground_control's side of it, for whoever reads the failure.
            common::signal(&gc, 2);
            let (_, _, gc_err) = common::finish(gc, Duration::from_secs(20));
            panic!(
                "run {run}: commands {commands:?}\nfleet_sim:\n{err}\nground_control:\n{gc_err}"
            );
        }
    }
    common::signal(&gc, 2);
    let (ok, _, err) = common::finish(gc, Duration::from_secs(20));
    assert!(ok, "{err}");
    // The last decision is epoch 100's, or 99's when fleet_sim exits before
    // its final states (epoch 100, after which nothing steps) reach
    // ground_control: seen once with the whole suite running.
    assert!(
        err.contains("a new fleet publishes /fleet/status at epoch 0 (epoch 100 decided)")
            || err.contains("a new fleet publishes /fleet/status at epoch 0 (epoch 99 decided)"),
        "{err}"
    );
}

#[test]
fn on_wall_time_a_time_aware_policy_sees_t_from_the_runs_first_epoch() {
    // dyn-quit-n5's policy reads t (its users move with time). On wall-clock
    // stamps the epoch is about 9e8 with 2 s epochs; ground_control counts
    // t from the run's first epoch, so the run over DDS in real time serves
    // exactly what the in-process run of the same scenario serves. (Its
    // planner base decides the quit epoch in about 0.4 s, 0.8 s on a loaded
    // 2-core machine: 0.5 s epochs made the test a race.)
    let domain = common::unique_domain(14);
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(common::file("bringup/scenarios/dyn-quit-n5.toml")).unwrap();
    let fast = dir.path().join("fast-dyn.toml");
    std::fs::write(
        &fast,
        format!("{base}\n[params]\nslot_s = 2.0\nmax_move_time_s = 1.8\nspeed_kmh = 1000.0\nhorizon = 10\n"),
    )
    .unwrap();
    let policy = "policies/dyn-quit-n5.toml";
    let local = common::uavreg(
        domain,
        &[
            "eval",
            "--scenario",
            common::s(&fast),
            "--controller",
            &format!("policy:{policy}"),
            "--json",
        ],
    )
    .output()
    .unwrap();
    assert!(
        local.status.success(),
        "{}",
        String::from_utf8_lossy(&local.stderr)
    );
    let local: Value = serde_json::from_slice(&local.stdout).unwrap();
    let gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            policy,
            "--epoch-period",
            "2.0",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            common::s(&fast),
            "--use-sim-time",
            "false",
            "--json",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let common::LoopEnd {
        ok,
        out,
        err,
        gc_ok,
        gc_err,
    } = common::end_loop(fleet, gc, Duration::from_secs(60));
    assert!(ok, "{err}");
    assert!(gc_ok, "{gc_err}");
    let run: Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(run["served"], local["served"], "{err}\n{gc_err}");
}
