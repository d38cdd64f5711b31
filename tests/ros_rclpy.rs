//! A real ROS 2 client beside the loop: rclpy 7.1.6 (Jazzy) on
//! rmw_fastrtps_cpp (Fast DDS 2.14.5), from PyPI's ros-jazzy-* wheels, with
//! uavreg_msgs' bindings built from `msg/` by rosidl (`bringup/setup.sh
//! --rclpy`). `tests/py/rclpy_peer.py` does what `ros2 topic echo`, `ros2
//! node info`, `ros2 topic info -v`, `ros2 service list -t` and `ros2 param`
//! do, and plays the fleet. Each test runs on its own DDS domain.

mod common;

use std::collections::BTreeSet;
use std::ffi::OsStr;
use std::io::BufRead;
use std::time::Duration;

use serde_json::Value;
use uavreg::control::trained::PolicyController;
use uavreg::env::Env;
use uavreg::episode::run_episode;
use uavreg::policy::Policy;
use uavreg::scenario::Scenario;

const SCENARIO: &str = "bringup/scenarios/quit-n5.toml";
const POLICY: &str = "policies/quit-n5.toml";

/// How far fleet_sim's UAVs may end from the in-process run's, in metres.
/// ground_control reads E from `BatteryState.percentage`, a float32 on the
/// wire, so the policy's state can differ from the in-process one in the 7th
/// digit (a blind policy's moves by up to 1.1e-4 m; the shipped quit-n5
/// policy's did not differ in 4 runs); the served users do not differ
/// (docs/ros.md, "What the loop adds").
const POSITION_TOLERANCE_M: f64 = 1e-2;

/// Reads `path` as JSON.
fn json(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The epochs a topic's rows carry (the first element of each), once each.
fn epochs(rows: &Value, scale: u64) -> BTreeSet<u64> {
    rows.as_array()
        .unwrap()
        .iter()
        .map(|r| r[0].as_u64().unwrap() / scale)
        .collect()
}

/// An rclpy echo of quit-n5's topics on `domain`, writing `out` when the
/// run is over, once it says its readers are up.
fn echo_ready(domain: u16, out: &std::path::Path) -> std::process::Child {
    let mut echo = common::rclpy_peer(
        domain,
        &[
            OsStr::new("echo"),
            out.as_os_str(),
            OsStr::new("--uavs"),
            OsStr::new("5"),
            OsStr::new("--timeout"),
            OsStr::new("120"),
        ],
    )
    .spawn()
    .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(echo.stdout.as_mut().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert_eq!(line.trim(), "ready");
    echo
}

/// The run's end: fleet_sim done, ground_control stopped, then the echo's
/// record of the run (`out`).
fn echo_of_the_run(
    fleet: std::process::Child,
    gc: std::process::Child,
    echo: std::process::Child,
    out: &std::path::Path,
) -> Value {
    let end = common::end_loop(fleet, gc, Duration::from_secs(120));
    assert!(end.ok, "fleet-sim failed:\n{}", end.err);
    let (echo_ok, _, echo_err) = common::finish(echo, Duration::from_secs(60));
    assert!(echo_ok, "{echo_err}");
    json(out)
}

#[test]
fn an_rclpy_echo_started_first_gets_every_epoch_of_the_run() {
    let domain = common::unique_domain(0);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("echo.json");
    // As a user does: the echo is up before the run starts.
    let echo = echo_ready(domain, &out);
    let gc = common::quit_n5_control(domain, &["--use-sim-time"])
        .spawn()
        .unwrap();
    // ground_control is up and matched with the echo before fleet_sim
    // starts, so fleet_sim finds its controller at once: only the discovery
    // settling keeps epoch 0 from going out before fleet_sim's writers
    // match the echo (with --discovery-settle 0 the echo lost epoch 0's
    // altitudes in 3 of 4 such runs).
    std::thread::sleep(Duration::from_secs(2));
    let fleet = common::uavreg(
        domain,
        &["fleet-sim", "--scenario", SCENARIO, "--json", "--quiet"],
    )
    .spawn()
    .unwrap();
    let got = echo_of_the_run(fleet, gc, echo, &out);
    let g = &got["got"];
    let all: BTreeSet<u64> = (0..=100).collect();
    for k in 1..=5 {
        // Stamps are the epoch's start on simulated time: 10 s an epoch.
        for leaf in ["pose", "battery"] {
            assert_eq!(
                epochs(&g[format!("/uav{k}/{leaf}")], 10),
                all,
                "/uav{k}/{leaf}"
            );
        }
        let cmd = epochs(&g[format!("/uav{k}/cmd")], 1);
        assert!((0..100).all(|t| cmd.contains(&t)), "/uav{k}/cmd: {cmd:?}");
        // Unstamped, never resent: exactly one per epoch.
        assert_eq!(got["counts"][format!("/uav{k}/altitude")], 101);
    }
    let status: Vec<&Value> = g["/fleet/status"].as_array().unwrap().iter().collect();
    let status_epochs: BTreeSet<u64> = status
        .iter()
        .map(|s| s["epoch"].as_u64().unwrap())
        .collect();
    assert_eq!(status_epochs, all);
    assert!(got["counts"]["/users"].as_u64().unwrap() >= 101);
    // fleet_sim's /diagnostics at the end of the run: bound to its
    // controller, UAV 1 quit (at epoch 20), the others serving.
    let d = &g["/diagnostics"];
    let fleet = newest_status(d, "fleet_sim: fleet").expect("fleet_sim's diagnostics");
    assert_eq!(fleet["level"], 0, "{fleet}");
    assert_eq!(fleet["values"]["epoch"], "100", "{fleet}");
    assert_eq!(fleet["values"]["epochs with commands missing"], "0");
    let uav1 = newest_status(d, "fleet_sim: uav1").unwrap();
    assert_eq!(
        (&uav1["level"], &uav1["values"]["status"]),
        (&1.into(), &"quit".into())
    );
    for k in 2..=5 {
        let u = newest_status(d, &format!("fleet_sim: uav{k}")).unwrap();
        assert_eq!(
            (&u["level"], &u["values"]["status"]),
            (&0.into(), &"serving".into()),
            "{u}"
        );
    }
    assert!(got["counts"]["/clock"].as_u64().unwrap() > 0);

    // What the echo saw is the in-process run: the same served users in
    // every epoch, the UAVs where the in-process run has them.
    let s = Scenario::load(&common::file(SCENARIO)).unwrap();
    let policy = Policy::load(&common::file(POLICY)).unwrap();
    let mut env = Env::new(s.config.clone());
    let ep = run_episode(&mut env, &mut PolicyController::new(policy));
    let mut served = vec![None; 101];
    for st in &status {
        served[st["epoch"].as_u64().unwrap() as usize] = st["served"].as_u64();
    }
    let want: Vec<Option<u64>> = ep.served.iter().map(|&n| Some(n as u64)).collect();
    assert_eq!(served, want);
    // /fleet/markers, decoded live: one array an epoch, the users coloured
    // by the UAV serving them, as many as were served.
    assert_eq!(epochs(&g["/fleet/markers"], 10), all);
    for row in g["/fleet/markers"].as_array().unwrap() {
        let t = (row[0].as_u64().unwrap() / 10) as usize;
        assert_eq!(row[1], 5 * 4 + 1, "{row}");
        assert_eq!(
            row[2],
            serde_json::json!(["coverage", "labels", "tracks", "uavs", "users"])
        );
        assert_eq!(row[3].as_u64().unwrap() as usize, env.users().len());
        assert_eq!(row[4].as_u64(), Some(ep.served[t] as u64), "epoch {t}");
    }
    let unit = s.config.params.unit_m;
    let mut worst = 0.0f64;
    for k in 0..5 {
        for row in g[format!("/uav{}/pose", k + 1)].as_array().unwrap() {
            let t = (row[0].as_u64().unwrap() / 10) as usize;
            let p = ep.frames[t][k].pos;
            let (x, y) = (row[1].as_f64().unwrap(), row[2].as_f64().unwrap());
            worst = worst.max((x - p.x * unit).hypot(y - p.y * unit));
        }
    }
    assert!(
        worst <= POSITION_TOLERANCE_M,
        "a UAV ended {worst} m from the in-process run"
    );
}

/// The topics of quit-n5 that `got` (an echo's record) lacks an epoch of:
/// every state, command, status and marker topic.
fn incomplete(got: &Value) -> Vec<String> {
    let g = &got["got"];
    let all: BTreeSet<u64> = (0..=100).collect();
    let mut lacking = Vec::new();
    for k in 1..=5 {
        for leaf in ["pose", "battery"] {
            if epochs(&g[format!("/uav{k}/{leaf}")], 10) != all {
                lacking.push(format!("/uav{k}/{leaf}"));
            }
        }
        let cmd = epochs(&g[format!("/uav{k}/cmd")], 1);
        if !(0..100).all(|t| cmd.contains(&t)) {
            lacking.push(format!("/uav{k}/cmd"));
        }
        if got["counts"][format!("/uav{k}/altitude")] != 101 {
            lacking.push(format!("/uav{k}/altitude"));
        }
    }
    let status: BTreeSet<u64> = g["/fleet/status"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["epoch"].as_u64().unwrap())
        .collect();
    if status != all {
        lacking.push("/fleet/status".into());
    }
    if epochs(&g["/fleet/markers"], 10) != all {
        lacking.push("/fleet/markers".into());
    }
    lacking
}

#[test]
fn an_echo_first_loses_nothing_when_both_nodes_start_together() {
    // The harder start (bringup/peers/echo-series.sh): no pause between the
    // nodes, so their endpoints are announced while the echo is still
    // discovering them; each run starts them a little later after the
    // echo, as a script that polls for the echo's "ready" does. Before
    // RustDDS announced them again, 9 of 30 such runs lost whole topics.
    for run in 0..6u16 {
        let domain = common::unique_domain(6 + run);
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("echo.json");
        let echo = echo_ready(domain, &out);
        std::thread::sleep(Duration::from_millis(20 * u64::from(run)));
        let gc = common::quit_n5_control(domain, &["--use-sim-time"])
            .spawn()
            .unwrap();
        let fleet = common::uavreg(domain, &["fleet-sim", "--scenario", SCENARIO, "--quiet"])
            .spawn()
            .unwrap();
        let lacking = incomplete(&echo_of_the_run(fleet, gc, echo, &out));
        assert!(
            lacking.is_empty(),
            "run {run}: the echo lacks epochs of {lacking:?}"
        );
    }
}

/// quit-n5 with 0.2 s epochs on simulated time in real time: both nodes
/// stay on the graph for some 20 s.
const SLOW: &str = "slot_s = 0.2\nmax_move_time_s = 0.18\nspeed_kmh = 5000.0\n";

#[test]
fn rclpy_sees_the_nodes_topics_services_and_parameters_as_ros2_tools_do() {
    let domain = common::unique_domain(1);
    let dir = tempfile::tempdir().unwrap();
    let scenario = common::quit_n5_with(dir.path(), "slow.toml", SLOW);
    let out = dir.path().join("graph.json");
    let gc = common::blind_quit_n5_control(domain, &["--use-sim-time", "--epoch-period", "0.2"])
        .spawn()
        .unwrap();
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            common::s(&scenario),
            "--lockstep",
            "false",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let inspector = common::rclpy_peer(domain, &[OsStr::new("graph"), out.as_os_str()])
        .output()
        .unwrap();
    common::signal(&fleet, 2);
    let _ = common::end_loop(fleet, gc, Duration::from_secs(30));
    assert!(
        inspector.status.success(),
        "{}",
        String::from_utf8_lossy(&inspector.stderr)
    );
    let r = json(&out);
    // ros2 node list
    assert_eq!(
        r["nodes"],
        serde_json::json!(["/fleet_sim", "/ground_control", "/inspector"])
    );
    let pair = |t: &str, ty: &str| serde_json::json!([t, [ty]]);
    let has = |list: &Value, item: &Value| list.as_array().unwrap().contains(item);
    // ros2 node info: /clock under the node that reads it (it was shown
    // under no node), every state and cmd topic, the parameter services.
    let gc_info = &r["info"]["ground_control"];
    let fs_info = &r["info"]["fleet_sim"];
    assert!(has(
        &gc_info["subscribers"],
        &pair("/clock", "rosgraph_msgs/msg/Clock")
    ));
    assert!(has(
        &fs_info["publishers"],
        &pair("/clock", "rosgraph_msgs/msg/Clock")
    ));
    for k in 1..=5 {
        let cmd = pair(&format!("/uav{k}/cmd"), "uavreg_msgs/msg/MoveCommand");
        assert!(has(&gc_info["publishers"], &cmd), "{gc_info}");
        assert!(has(&fs_info["subscribers"], &cmd), "{fs_info}");
        for (leaf, ty) in [
            ("pose", "geometry_msgs/msg/PoseStamped"),
            ("battery", "sensor_msgs/msg/BatteryState"),
            ("altitude", "std_msgs/msg/Float64"),
        ] {
            let t = pair(&format!("/uav{k}/{leaf}"), ty);
            assert!(has(&gc_info["subscribers"], &t), "{gc_info}");
            assert!(has(&fs_info["publishers"], &t), "{fs_info}");
        }
    }
    assert!(has(
        &gc_info["subscribers"],
        &pair("/users", "geometry_msgs/msg/PoseArray")
    ));
    for srv in [
        "describe_parameters",
        "get_parameter_types",
        "get_parameters",
        "list_parameters",
        "set_parameters",
        "set_parameters_atomically",
    ] {
        for node in ["ground_control", "fleet_sim"] {
            let ty = format!(
                "rcl_interfaces/srv/{}",
                srv.split('_')
                    .map(|w| w[..1].to_uppercase() + &w[1..])
                    .collect::<String>()
            );
            let s = pair(&format!("/{node}/{srv}"), &ty);
            assert!(has(&r["info"][node]["services"], &s), "{node}: {s}");
            // ros2 service list -t
            assert!(has(&r["services"], &s), "{s}");
        }
    }
    // ros2 topic list -t: one type per topic.
    for t in r["topics"].as_array().unwrap() {
        assert_eq!(t[1].as_array().unwrap().len(), 1, "{t}");
    }
    // ros2 topic info -v: who, with which QoS.
    let ti = &r["topic_info"];
    assert_eq!(
        ti["/uav1/cmd"]["publishers"],
        serde_json::json!([[
            "ground_control",
            "/",
            "uavreg_msgs/msg/MoveCommand",
            "PUBLISHER",
            "RELIABLE",
            "VOLATILE"
        ]])
    );
    assert_eq!(
        ti["/uav1/pose"]["subscribers"],
        serde_json::json!([[
            "ground_control",
            "/",
            "geometry_msgs/msg/PoseStamped",
            "SUBSCRIPTION",
            "BEST_EFFORT",
            "VOLATILE"
        ]])
    );
    let clock_readers: Vec<&str> = ti["/clock"]["subscribers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e[0].as_str().unwrap())
        .collect();
    assert_eq!(clock_readers, vec!["fleet_sim", "ground_control"]);
    // ros2 topic info -v's "Topic type hash": every endpoint of ours
    // announces its type's hash (USER_DATA), and it is the one we compute,
    // which rclpy's own endpoints (rmw_fastrtps) announce too.
    let ours: std::collections::HashMap<String, String> = uavreg::ros::msg::announced_type_hashes()
        .into_iter()
        .map(|(pkg, name, hash)| (format!("{pkg}/msg/{name}"), hash))
        .collect();
    let mut checked = 0;
    for t in r["topics"].as_array().unwrap() {
        let (topic, ty) = (t[0].as_str().unwrap(), t[1][0].as_str().unwrap());
        for e in r["type_hashes"][topic].as_array().unwrap() {
            let (node, hash) = (e[0].as_str().unwrap(), e[2].as_str().unwrap());
            if node == "ground_control" || node == "fleet_sim" {
                assert_eq!(
                    Some(&hash.to_string()),
                    ours.get(ty),
                    "{node} on {topic} ({ty})"
                );
                checked += 1;
            } else if let Some(want) = ours.get(ty) {
                assert_eq!(hash, want, "rclpy's {node} on {topic} ({ty})");
            }
        }
    }
    assert!(
        checked >= 30,
        "only {checked} endpoints of ours checked: {}",
        r["type_hashes"]
    );
    // ros2 param list/get/set/describe, from rclpy's parameter client.
    common::check_param_replies(&r);
}

fn peer_state(x: &str, y: f64, pct: f64) -> Value {
    serde_json::json!({"x": x, "y": y, "z": 300.0, "percentage": pct, "altitude": 300.0})
}

#[test]
fn an_rclpy_fleet_is_answered_by_ground_control_every_epoch() {
    let domain = common::unique_domain(2);
    let dir = tempfile::tempdir().unwrap();
    let gc = common::blind_quit_n5_control(domain, &["--decision-timeout", "1.0"])
        .spawn()
        .unwrap();
    let states = vec![
        peer_state("200", 300.0, 0.175),
        peer_state("500", 500.0, 1.0),
        peer_state("700", 200.0, 1.0),
        peer_state("300", 700.0, 1.0),
        peer_state("800", 800.0, 1.0),
    ];
    let mut moved = states.clone();
    moved[1] = peer_state("100", 100.0, 0.9);
    let plan = serde_json::json!({
        "uavs": ["uav1", "uav2", "uav3", "uav4", "uav5"],
        "timeout": 30,
        "epochs": [
            {"epoch": 0, "states": states},
            {"epoch": 1, "states": moved},
            {"epoch": 2, "states": moved},
        ],
    });
    let plan_path = dir.path().join("plan.json");
    let out = dir.path().join("fleet.json");
    std::fs::write(&plan_path, plan.to_string()).unwrap();
    let peer = common::rclpy_peer(
        domain,
        &[OsStr::new("fleet"), plan_path.as_os_str(), out.as_os_str()],
    )
    .output()
    .unwrap();
    common::signal(&gc, 2);
    let (gc_ok, _, gc_err) = common::finish(gc, Duration::from_secs(20));
    assert!(
        peer.status.success(),
        "{}",
        String::from_utf8_lossy(&peer.stderr)
    );
    assert!(gc_ok, "{gc_err}");
    let got = json(&out);
    assert_eq!(got["matched"], true, "rclpy never matched ground_control");
    for k in 1..=5 {
        let cmds = got["cmds"][format!("uav{k}")].as_array().unwrap();
        let seen: BTreeSet<u64> = cmds.iter().map(|c| c[0].as_u64().unwrap()).collect();
        assert_eq!(seen, (0..3).collect(), "uav{k}: {cmds:?}");
        for c in cmds {
            let t = c[0].as_u64().unwrap();
            assert_eq!(c[3].as_u64(), Some(10 * t), "stamp = start of epoch");
            assert_eq!(c[4], "map");
            let (dir, dist) = (c[1].as_f64().unwrap(), c[2].as_f64().unwrap());
            assert!((0.0..std::f64::consts::TAU).contains(&dir), "{c}");
            assert!(dist >= 0.0 && dist.is_finite(), "{c}");
        }
    }
    // UAV 2 moved between epochs 0 and 1: its command changed.
    let uav2 = got["cmds"]["uav2"].as_array().unwrap();
    assert_ne!((&uav2[0][1], &uav2[0][2]), (&uav2[1][1], &uav2[1][2]));
    // ground_control's /rosout reached rclpy (keep-last, transient local).
    assert!(
        got["rosout"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m["name"] == "ground_control"),
        "{}",
        got["rosout"]
    );
}

/// The newest status named `name` among the DiagnosticArrays `arrays`.
fn newest_status<'a>(arrays: &'a Value, name: &str) -> Option<&'a Value> {
    arrays
        .as_array()
        .unwrap()
        .iter()
        .rev()
        .flat_map(|a| a.as_array().unwrap())
        .find(|s| s["name"] == name)
}

#[test]
fn ground_control_s_diagnostics_say_each_uav_and_the_controller_to_rclpy() {
    let domain = common::unique_domain(3);
    let dir = tempfile::tempdir().unwrap();
    let gc = common::blind_quit_n5_control(domain, &["--decision-timeout", "0.5"])
        .spawn()
        .unwrap();
    // Six epochs: UAV 1's battery falls to E_Thre (150 of 2000) at epoch 2;
    // UAV 5 says nothing after epoch 0, so it is stale from epoch 3
    // (`stale_after` 3) and those epochs are decided on the timeout.
    let good = vec![
        peer_state("200", 300.0, 0.5),
        peer_state("500", 500.0, 1.0),
        peer_state("700", 200.0, 1.0),
        peer_state("300", 700.0, 1.0),
        peer_state("800", 800.0, 1.0),
    ];
    let mut epochs = vec![serde_json::json!({"epoch": 0, "states": good})];
    for t in 1..6 {
        let mut st = good.clone();
        if t >= 2 {
            st[0] = peer_state("200", 300.0, 0.07);
        }
        st[4] = Value::Null;
        epochs.push(serde_json::json!({"epoch": t, "states": st}));
    }
    let plan = serde_json::json!({
        "uavs": ["uav1", "uav2", "uav3", "uav4", "uav5"],
        "timeout": 60,
        "linger": 1.5,
        "epochs": epochs,
    });
    let plan_path = dir.path().join("plan.json");
    let out = dir.path().join("fleet.json");
    std::fs::write(&plan_path, plan.to_string()).unwrap();
    let peer = common::rclpy_peer(
        domain,
        &[OsStr::new("fleet"), plan_path.as_os_str(), out.as_os_str()],
    )
    .output()
    .unwrap();
    common::signal(&gc, 2);
    let (gc_ok, _, gc_err) = common::finish(gc, Duration::from_secs(20));
    assert!(
        peer.status.success(),
        "{}",
        String::from_utf8_lossy(&peer.stderr)
    );
    assert!(gc_ok, "{gc_err}");
    let got = json(&out);
    let d = &got["diagnostics"];
    // One a second while the peer listened (some 4 s, matched late on a
    // loaded machine).
    assert!(d.as_array().unwrap().len() >= 2, "{d}");
    let level = |name: &str| {
        newest_status(d, name).unwrap_or_else(|| panic!("no status {name}: {d}"))["level"]
            .as_u64()
            .unwrap()
    };
    // OK = 0, WARN = 1, ERROR = 2, STALE = 3 (diagnostic_msgs).
    assert_eq!(level("ground_control: uav1"), 1, "{d}");
    for k in 2..=4 {
        assert_eq!(level(&format!("ground_control: uav{k}")), 0, "{d}");
    }
    assert_eq!(level("ground_control: uav5"), 3, "{d}");
    let uav1 = newest_status(d, "ground_control: uav1").unwrap();
    assert_eq!(uav1["hardware_id"], "uav1");
    assert_eq!(uav1["values"]["battery E (unit·s)"], "140.0", "{uav1}");
    let ctl = newest_status(d, "ground_control: controller").unwrap();
    assert!(
        ctl["values"]["in charge"]
            .as_str()
            .unwrap()
            .contains("blind-quit-n5"),
        "{ctl}"
    );
    assert_eq!(ctl["values"]["guard"], "off");
    assert_eq!(ctl["values"]["epochs decided"], "6", "{ctl}");
    let timeouts: u64 = ctl["values"]["decided on the timeout"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!(timeouts >= 1, "{ctl}");
}

#[test]
fn states_ahead_of_a_lagging_clock_wait_for_it_instead_of_being_dropped() {
    // On simulated time with a /clock that lags the states by six epochs
    // (best effort and read by the spinner thread, it can on a loaded
    // machine), each epoch's states are held until the clock gets there,
    // and every epoch is decided on its states, none on the timeout.
    let domain = common::unique_domain(4);
    let dir = tempfile::tempdir().unwrap();
    let gc =
        common::blind_quit_n5_control(domain, &["--use-sim-time", "--decision-timeout", "5.0"])
            .spawn()
            .unwrap();
    let states = vec![
        peer_state("200", 300.0, 0.5),
        peer_state("500", 500.0, 1.0),
        peer_state("700", 200.0, 1.0),
        peer_state("300", 700.0, 1.0),
        peer_state("800", 800.0, 1.0),
    ];
    // The first epoch with the clock on time (an unstamped altitude counts
    // for the newest stamped epoch, and before any there is none).
    let epochs: Vec<Value> = (10..14)
        .map(|t| {
            let before = if t == 10 { t } else { t - 6 };
            serde_json::json!({"epoch": t, "states": states, "clock": [before, t]})
        })
        .collect();
    let plan = serde_json::json!({
        "uavs": ["uav1", "uav2", "uav3", "uav4", "uav5"],
        "timeout": 60,
        "epochs": epochs,
    });
    let plan_path = dir.path().join("plan.json");
    let out = dir.path().join("fleet.json");
    std::fs::write(&plan_path, plan.to_string()).unwrap();
    let peer = common::rclpy_peer(
        domain,
        &[OsStr::new("fleet"), plan_path.as_os_str(), out.as_os_str()],
    )
    .output()
    .unwrap();
    common::signal(&gc, 2);
    let (gc_ok, _, gc_err) = common::finish(gc, Duration::from_secs(20));
    assert!(
        peer.status.success(),
        "{}",
        String::from_utf8_lossy(&peer.stderr)
    );
    assert!(gc_ok, "{gc_err}");
    let got = json(&out);
    for k in 1..=5 {
        let seen: BTreeSet<u64> = got["cmds"][format!("uav{k}")]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c[0].as_u64().unwrap())
            .collect();
        assert_eq!(seen, (10..14).collect(), "uav{k}\n{gc_err}");
    }
    assert!(!gc_err.contains("ahead of the clock"), "{gc_err}");
    assert!(!gc_err.contains("on the timeout"), "{gc_err}");
}

#[test]
fn our_type_hashes_equal_rosidl_s_for_every_type_we_put_on_a_topic() {
    use uavreg::ros::msg::{
        BatteryState, Clock, DiagnosticArray, FleetConstants, FleetStatus, Float64, MoveCommand,
        PoseArray, PoseStamped, type_hash,
    };
    // rosidl's type descriptions: the wheels' own (VENV/share/PKG/msg/), and
    // those the bindings build wrote for uavreg_msgs.
    let py = common::rclpy_python();
    let bindings = py.parent().unwrap();
    let venv = bindings.parent().unwrap();
    let rosidl = |pkg: &str, name: &str| -> String {
        let path = if pkg == "uavreg_msgs" {
            bindings.join(format!("share/uavreg_msgs/type_description/{name}.json"))
        } else {
            venv.join(format!("share/{pkg}/msg/{name}.json"))
        };
        let d = json(&path);
        let want = format!("{pkg}/msg/{name}");
        let h = d["type_hashes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|h| h["type_name"] == want.as_str())
            .unwrap_or_else(|| panic!("{}: no hash of {want}", path.display()));
        h["hash_string"].as_str().unwrap().to_string()
    };
    let ours = uavreg::ros::msg::announced_type_hashes();
    let mut seen: Vec<String> = ours.iter().map(|(p, n, _)| format!("{p}/{n}")).collect();
    seen.sort();
    for want in [
        ("std_msgs", "Float64", type_hash::<Float64>()),
        ("geometry_msgs", "PoseStamped", type_hash::<PoseStamped>()),
        ("geometry_msgs", "PoseArray", type_hash::<PoseArray>()),
        ("sensor_msgs", "BatteryState", type_hash::<BatteryState>()),
        ("rosgraph_msgs", "Clock", type_hash::<Clock>()),
        (
            "diagnostic_msgs",
            "DiagnosticArray",
            type_hash::<DiagnosticArray>(),
        ),
        ("uavreg_msgs", "MoveCommand", type_hash::<MoveCommand>()),
        ("uavreg_msgs", "FleetStatus", type_hash::<FleetStatus>()),
        (
            "uavreg_msgs",
            "FleetConstants",
            type_hash::<FleetConstants>(),
        ),
    ] {
        assert!(ours.contains(&want), "{}/{} is announced", want.0, want.1);
    }
    assert!(seen.contains(&"rcl_interfaces/Log".to_string()), "{seen:?}");
    for (pkg, name, hash) in ours {
        assert_eq!(hash, rosidl(pkg, name), "{pkg}/msg/{name}");
    }
}

#[test]
fn a_lifecycle_manager_in_rclpy_drives_ground_control_through_every_transition() {
    let domain = common::unique_domain(5);
    let dir = tempfile::tempdir().unwrap();
    let scenario = common::quit_n5_with(dir.path(), "slow.toml", SLOW);
    let out = dir.path().join("lifecycle.json");
    let report = dir.path().join("report.json");
    let gc = common::blind_quit_n5_control(
        domain,
        &[
            "--use-sim-time",
            "--epoch-period",
            "0.2",
            "--autostart",
            "false",
            "--report-json",
            common::s(&report),
        ],
    )
    .spawn()
    .unwrap();
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            common::s(&scenario),
            "--lockstep",
            "false",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let manager = common::rclpy_peer(
        domain,
        &[
            OsStr::new("lifecycle"),
            out.as_os_str(),
            OsStr::new("--uavs"),
            OsStr::new("5"),
        ],
    )
    .output()
    .unwrap();
    // `shutdown` ends ground_control by itself.
    let (gc_ok, _, gc_err) = common::finish(gc, Duration::from_secs(20));
    common::signal(&fleet, 2);
    let _ = common::finish(fleet, Duration::from_secs(20));
    assert!(
        manager.status.success(),
        "{}",
        String::from_utf8_lossy(&manager.stderr)
    );
    assert!(gc_ok, "{gc_err}");
    assert_eq!(
        json(&report)["stopped_by"],
        "lifecycle shutdown",
        "{gc_err}"
    );
    let r = json(&out);
    // The states and the transition graph are rclpy's own lifecycle node's.
    assert_eq!(r["ours"], r["reference"]);
    assert_eq!(r["ours"]["graph"].as_array().unwrap().len(), 25);
    assert_eq!(r["initial"]["state"], "unconfigured");
    assert_eq!(
        r["initial"]["available"],
        serde_json::json!([[1, "configure"], [5, "shutdown"]])
    );
    let steps = r["steps"].as_array().unwrap();
    let outcome: Vec<(bool, &str)> = steps[..7]
        .iter()
        .map(|s| {
            (
                s["success"].as_bool().unwrap(),
                s["state"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        outcome,
        vec![
            (true, "inactive"),
            (true, "active"),
            (true, "inactive"),
            (false, "inactive"), // deactivate is not a transition of inactive
            (true, "active"),
            (true, "inactive"),
            (true, "unconfigured"),
        ]
    );
    assert_eq!(steps[7]["success"], true, "shutdown");
    assert_eq!(
        steps[2]["available"],
        serde_json::json!([[2, "cleanup"], [3, "activate"], [6, "shutdown"]])
    );
    // Commands: none before configure; hovers while inactive; the policy's
    // moves while active; hovers from the epoch after deactivate; none
    // after cleanup.
    let cmds: Vec<(f64, u64, f64)> = r["cmds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c[0].as_f64().unwrap(),
                c[2].as_u64().unwrap(),
                c[3].as_f64().unwrap(),
            )
        })
        .collect();
    // `t`: when step i's reply came; `sent`: when its request left. A
    // command in the new state can come before the reply (seen under load:
    // the first move of an activate 0.2 s before its reply).
    let t = |i: usize| steps[i]["t"].as_f64().unwrap();
    let sent = |i: usize| steps[i]["sent"].as_f64().unwrap();
    let newest = |i: usize| steps[i]["newest_epoch"].as_i64().unwrap();
    let within = |a: f64, b: f64| cmds.iter().filter(move |c| c.0 > a && c.0 < b);
    assert_eq!(
        within(0.0, sent(0)).count(),
        0,
        "commands while unconfigured"
    );
    let inactive: Vec<_> = within(t(0), sent(1)).collect();
    assert!(inactive.len() >= 10, "{} hovers", inactive.len());
    assert!(inactive.iter().all(|c| c.2 == 0.0), "{inactive:?}");
    assert!(
        within(t(1), t(2)).any(|c| c.2 > 0.0),
        "the active policy moves"
    );
    let after = newest(2) + 1;
    let hovers: Vec<_> = cmds
        .iter()
        .filter(|c| c.1 as i64 > after && c.0 < sent(4))
        .collect();
    assert!(
        hovers.len() >= 10,
        "{} hovers after deactivate",
        hovers.len()
    );
    assert!(hovers.iter().all(|c| c.2 == 0.0), "{hovers:?}");
    let late = cmds.iter().filter(|c| c.1 as i64 > newest(6) + 1).count();
    assert_eq!(late, 0, "commands after cleanup");
    // ~/transition_event: each transition and its result, as rcl_lifecycle
    // names them.
    let ev = |id: u8, label: &str, from: &str, to: &str| serde_json::json!([id, label, from, to]);
    let ok = "transition_success";
    assert_eq!(
        r["events"],
        serde_json::json!([
            ev(1, "configure", "unconfigured", "configuring"),
            ev(10, ok, "configuring", "inactive"),
            ev(3, "activate", "inactive", "activating"),
            ev(30, ok, "activating", "active"),
            ev(4, "deactivate", "active", "deactivating"),
            ev(40, ok, "deactivating", "inactive"),
            ev(3, "activate", "inactive", "activating"),
            ev(30, ok, "activating", "active"),
            ev(4, "deactivate", "active", "deactivating"),
            ev(40, ok, "deactivating", "inactive"),
            ev(2, "cleanup", "inactive", "cleaningup"),
            ev(20, ok, "cleaningup", "unconfigured"),
            ev(5, "shutdown", "unconfigured", "shuttingdown"),
            ev(50, ok, "shuttingdown", "finalized"),
        ])
    );
}
