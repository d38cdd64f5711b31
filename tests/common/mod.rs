//! Shared by the tests: the Python peers' interpreters, unique DDS
//! domains, and running `uavreg` as a child process.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The interpreter of the Python peers (cyclonedds, rosbags): from
/// `UAVREG_ROS_PYTHON` (set by bringup/ros-py-env.sh) or the default venv,
/// which `bringup/setup.sh --ros-py` makes when it is not there yet.
pub fn ros_python() -> PathBuf {
    static READY: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    READY
        .get_or_init(|| peer_python("UAVREG_ROS_PYTHON", "--ros-py", "ros-py-env.sh"))
        .clone()
}

/// A Python peer's interpreter: `$var` when it names one, else the venv
/// that `bringup/setup.sh FLAG` makes (once per machine: a venv and pip, no
/// root; one test binary at a time, setup.sh checking what is there first)
/// and `bringup/ENV_SCRIPT` names.
pub fn peer_python(var: &str, flag: &str, env_script: &str) -> PathBuf {
    if let Ok(p) = std::env::var(var)
        && !p.is_empty()
        && Path::new(&p).exists()
    {
        return PathBuf::from(p);
    }
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "exec 9>\"${{TMPDIR:-/tmp}}/uavreg{flag}.lock\" && flock 9 && \
             bash bringup/setup.sh {flag} >&2 && \
             source bringup/{env_script} && printf %s \"${var}\""
        ))
        .current_dir(root())
        .output()
        .expect("bash");
    let p = PathBuf::from(String::from_utf8_lossy(&out.stdout).to_string());
    assert!(
        out.status.success() && p.exists(),
        "bringup/setup.sh {flag}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    p
}

/// A DDS domain no other test uses at the same time: `slot` (0..20) tells
/// the tests of one binary apart (they run in parallel threads, and DDS
/// discovery would join them), the process id runs apart from a stale run.
/// Stays ≤ 209 (domains above 232 have no ports).
pub fn unique_domain(slot: u16) -> u16 {
    assert!(slot < 20);
    10 + (std::process::id() % 10) as u16 * 20 + slot
}

/// `uavreg ARGS` on domain `domain`, stdout and stderr piped.
pub fn uavreg(domain: u16, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_uavreg"));
    c.args(args)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// ground_control serving the shipped quit-n5 policy on `domain`, logging
/// only warnings, with `extra` flags (`--use-sim-time`, `--ros-args …`).
pub fn quit_n5_control(domain: u16, extra: &[&str]) -> Command {
    let mut args = vec![
        "ground-control",
        "--policy",
        "policies/quit-n5.toml",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    uavreg(domain, &args)
}

/// quit-n5 with `params` as its `[params]` table, written to `dir/name`.
pub fn quit_n5_with(dir: &Path, name: &str, params: &str) -> PathBuf {
    let base = std::fs::read_to_string(file("bringup/scenarios/quit-n5.toml")).unwrap();
    assert!(!base.contains("[params]"));
    let path = dir.join(name);
    std::fs::write(&path, format!("{base}\n[params]\n{params}")).unwrap();
    path
}

/// A blind quit-n5 policy (the paper's state only, no users): the one
/// shipped before the families of days, kept as test data. Tests in which a
/// peer plays the fleet without `/users` run it: a residual policy would
/// wait for the users there.
pub const BLIND_QUIT_N5: &str = "tests/data/blind-quit-n5.toml";

/// ground_control serving [`BLIND_QUIT_N5`] on `domain`, logging only
/// warnings, with `extra` flags.
pub fn blind_quit_n5_control(domain: u16, extra: &[&str]) -> Command {
    let mut args = vec!["ground-control", "--policy", BLIND_QUIT_N5, "--quiet"];
    args.extend_from_slice(extra);
    uavreg(domain, &args)
}

/// The Python peer `tests/py/SCRIPT` on `domain`, with `args`.
pub fn py_peer(domain: u16, script: &str, args: &[&std::ffi::OsStr]) -> Command {
    let mut c = Command::new(ros_python());
    c.arg(file(&format!("tests/py/{script}")))
        .args(args)
        .env("ROS_DOMAIN_ID", domain.to_string());
    c
}

/// Sends `sig` (e.g. libc SIGINT = 2) to a child.
pub fn signal(child: &Child, sig: i32) {
    let _ = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(child.id().to_string())
        .status();
}

/// Sends `sig` to a child and waits for it to exit; kills it and panics
/// when it is still running after `within` (a node that ignores SIGINT is
/// a failure, not a hung test).
pub fn stop_within(child: &mut Child, sig: i32, within: std::time::Duration) -> ExitStatus {
    signal(child, sig);
    let t0 = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait for the child") {
            return status;
        }
        if t0.elapsed() > within {
            let _ = child.kill();
            let _ = child.wait();
            panic!("still running {within:?} after signal {sig}; killed");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// A file under the repository.
pub fn file(rel: &str) -> PathBuf {
    root().join(rel)
}

/// Path as &str.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A dense actor of widths `dims` with deterministic weights in
/// ±`scale`/2, drawn by xorshift from the non-zero `state`.
pub fn xorshift_weights(dims: &[usize], state: u32, scale: f32) -> uavreg::policy::ActorWeights {
    let mut s = state;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        (s as f32 / u32::MAX as f32 - 0.5) * scale
    };
    uavreg::policy::ActorWeights {
        layers: dims
            .windows(2)
            .map(|d| uavreg::policy::LayerWeights {
                out: d[1],
                inp: d[0],
                weight: (0..d[0] * d[1]).map(|_| next()).collect(),
                bias: (0..d[1]).map(|_| next()).collect(),
            })
            .collect(),
    }
}

/// Waits for `child` (at most `limit`), then returns (success, stdout, stderr).
pub fn finish(mut child: Child, limit: std::time::Duration) -> (bool, String, String) {
    let t0 = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let mut out = String::new();
    let mut err = String::new();
    if let Some(mut o) = child.stdout.take() {
        std::io::Read::read_to_string(&mut o, &mut out).unwrap();
    }
    if let Some(mut e) = child.stderr.take() {
        std::io::Read::read_to_string(&mut e, &mut err).unwrap();
    }
    (status.success(), out, err)
}

/// How a headless run ended: fleet_sim's success, stdout and stderr, then
/// ground_control's success and stderr.
pub struct LoopEnd {
    pub ok: bool,
    pub out: String,
    pub err: String,
    pub gc_ok: bool,
    pub gc_err: String,
}

/// Waits for fleet_sim (at most `limit`), then stops ground_control with
/// SIGINT (a clean shutdown) and waits for it (at most 20 s).
pub fn end_loop(fleet: Child, gc: Child, limit: std::time::Duration) -> LoopEnd {
    let (ok, out, err) = finish(fleet, limit);
    signal(&gc, 2);
    let (gc_ok, _, gc_err) = finish(gc, std::time::Duration::from_secs(20));
    LoopEnd {
        ok,
        out,
        err,
        gc_ok,
        gc_err,
    }
}

/// The rclpy peer's interpreter (`tests/py/rclpy_peer.py`): from
/// `UAVREG_RCLPY_PYTHON` (set by bringup/rclpy-env.sh) or the wrapper that
/// `bringup/setup.sh --rclpy` makes when it is not there yet.
pub fn rclpy_python() -> PathBuf {
    static READY: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    READY
        .get_or_init(|| peer_python("UAVREG_RCLPY_PYTHON", "--rclpy", "rclpy-env.sh"))
        .clone()
}

/// `tests/py/rclpy_peer.py ARGS` on `domain`, stdout and stderr piped.
pub fn rclpy_peer(domain: u16, args: &[&std::ffi::OsStr]) -> Command {
    let mut c = Command::new(rclpy_python());
    c.arg(file("tests/py/rclpy_peer.py"))
        .args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// What `ros2 param list/get/set/describe` of /ground_control (serving the
/// quit-n5 policy or the blind one) must have answered: `r` as
/// `tests/py/param_client.py` (Cyclone DDS) and `tests/py/rclpy_peer.py
/// graph` (rclpy) write it.
pub fn check_param_replies(r: &serde_json::Value) {
    let names: Vec<&str> = r["list"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let mut want = uavreg::ros::rcl::params::names(uavreg::ros::rcl::params::GROUND_CONTROL);
    want.push("use_sim_time");
    want.sort();
    want.dedup();
    assert_eq!(names, want);
    // get: a double, a string, a string array, and NOT_SET for a stranger.
    assert_eq!(r["get"][0]["type"], 3);
    assert_eq!(r["get"][0]["double"], 2.0);
    assert!(
        r["get"][1]["string"]
            .as_str()
            .unwrap()
            .ends_with("quit-n5.toml")
    );
    assert_eq!(r["get"][2]["string_array"].as_array().unwrap().len(), 5);
    assert_eq!(r["get"][3]["type"], 0);
    // set: a good value taken; a wrong type, a read-only parameter and a
    // value out of range refused, each with its reason.
    let set = r["set"].as_array().unwrap();
    assert_eq!(set[0]["ok"], true, "{set:?}");
    for (i, why) in [(1, "epoch_period"), (2, "read-only"), (3, "[0, 3600]")] {
        assert_eq!(set[i]["ok"], false, "{set:?}");
        assert!(set[i]["reason"].as_str().unwrap().contains(why), "{set:?}");
    }
    assert_eq!(r["after"][0]["integer"], 5);
    // describe: the table's description, range and read-only flag.
    let d = r["describe"].as_array().unwrap();
    let spec =
        |n| uavreg::ros::rcl::params::find(uavreg::ros::rcl::params::GROUND_CONTROL, n).unwrap();
    assert!(
        d[0]["description"]
            .as_str()
            .unwrap()
            .starts_with(spec("decision_timeout").description)
    );
    assert_eq!(d[0]["float_range"], serde_json::json!([[0.0, 3600.0]]));
    assert_eq!(d[0]["read_only"], false);
    assert_eq!(d[1]["int_range"], serde_json::json!([[1, 1_000_000]]));
    assert_eq!(d[2]["name"], "policy");
    assert_eq!(d[2]["read_only"], true);
}
