//! DDS-Security (SROS2) with a keystore made by bringup/keystore.sh: under
//! `ROS_SECURITY_STRATEGY=Enforce` a node without valid credentials (no
//! such enclave, a permissions document whose signature no longer holds,
//! or a build without the `security` feature) refuses to start in one
//! line, and a valid enclave lets it start secured. The headless loop,
//! secured, scores as it does unsecured, while a stranger on the domain (a
//! plain Cyclone DDS participant, tests/py/stranger.py) neither commands the
//! fleet nor reads any of its topics.

mod common;

use std::process::Command;

const POLICY: &str = "policies/quit-n5.toml";

fn keystore(dir: &std::path::Path) -> std::path::PathBuf {
    let ks = dir.join("keystore");
    let out = Command::new("bash")
        .arg(common::file("bringup/keystore.sh"))
        .arg(&ks)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "keystore.sh: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    ks
}

fn secured(cmd: &mut Command, ks: &std::path::Path) {
    cmd.env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_STRATEGY", "Enforce")
        .env("ROS_SECURITY_KEYSTORE", ks);
}

#[test]
fn enforce_without_valid_credentials_refuses_in_one_line() {
    let domain = common::unique_domain(1);
    let dir = tempfile::tempdir().unwrap();
    let ks = keystore(dir.path());
    // No such enclave; then an enclave whose permissions were tampered with.
    let tampered = ks.join("enclaves/ground_control/permissions.p7s");
    for (enclave, tamper) in [("/nobody", false), ("/ground_control", true)] {
        if tamper {
            let t = std::fs::read_to_string(&tampered).unwrap();
            std::fs::write(&tampered, t.replace("rt/*/cmd", "rt/*/cmX")).unwrap();
        }
        let mut gc = common::uavreg(
            domain,
            &[
                "ground-control",
                "--policy",
                POLICY,
                "--ros-args",
                "--enclave",
                enclave,
            ],
        );
        secured(&mut gc, &ks);
        let out = gc.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{enclave}: started");
        let lines: Vec<&str> = err
            .lines()
            .filter(|l| !l.starts_with("[WARN  ") && !l.starts_with("[ERROR "))
            .collect();
        assert_eq!(lines.len(), 1, "{enclave}: {err}");
        assert!(
            lines[0].contains("refusing to start unsecured"),
            "{enclave}: {err}"
        );
    }
}

#[test]
#[cfg(feature = "security")]
fn a_valid_enclave_starts_secured() {
    let domain = common::unique_domain(2);
    let dir = tempfile::tempdir().unwrap();
    let ks = keystore(dir.path());
    let mut gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            POLICY,
            "--ros-args",
            "--enclave",
            "/ground_control",
        ],
    );
    secured(&mut gc, &ks);
    let gc = gc.spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_secs(2));
    common::signal(&gc, 2);
    let out = gc.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("driving 5 UAVs"), "{err}");
    assert!(!err.contains("unsecured"), "{err}");
}

/// What one headless quit-n5 run with a stranger on its domain gave.
#[cfg(feature = "security")]
struct Run {
    /// fleet_sim's `--json` report.
    report: serde_json::Value,
    /// The stranger's: samples read per topic, writers matched.
    stranger: serde_json::Value,
}

/// The stranger joins `domain` first, flooding every /uavK/cmd; then
/// ground_control and fleet_sim run quit-n5 in lockstep, secured with the
/// keystore `ks` when it is given.
#[cfg(feature = "security")]
fn loop_with_a_stranger(domain: u16, ks: Option<&std::path::Path>, dir: &std::path::Path) -> Run {
    use std::ffi::OsStr;
    use std::time::Duration;
    let out = dir.join(format!("stranger-{domain}.json"));
    let uavs = "uav1,uav2,uav3,uav4,uav5";
    let stranger = common::py_peer(
        domain,
        "stranger.py",
        &[OsStr::new(uavs), OsStr::new("60"), out.as_os_str()],
    )
    .spawn()
    .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let enclave = |name: &'static str| -> Vec<&'static str> {
        if ks.is_some() {
            vec!["--ros-args", "--enclave", name]
        } else {
            vec![]
        }
    };
    // The blind policy: secured, /users has not reached ground_control in
    // our runs (docs/ros.md, DDS-Security), and a residual policy then
    // decides every epoch on its timeout.
    let mut gc = common::blind_quit_n5_control(domain, &enclave("/ground_control"));
    let mut args = vec![
        "fleet-sim",
        "--scenario",
        "bringup/scenarios/quit-n5.toml",
        "--json",
        "--quiet",
    ];
    args.extend(enclave("/fleet_sim"));
    let mut fleet = common::uavreg(domain, &args);
    if let Some(ks) = ks {
        secured(&mut gc, ks);
        secured(&mut fleet, ks);
    }
    let gc = gc.spawn().unwrap();
    let common::LoopEnd {
        ok,
        out: report,
        err,
        gc_ok,
        gc_err,
    } = common::end_loop(fleet.spawn().unwrap(), gc, Duration::from_secs(120));
    common::signal(&stranger, 15);
    let (_, _, stranger_err) = common::finish(stranger, Duration::from_secs(20));
    assert!(ok, "fleet-sim failed:\n{err}");
    assert!(gc_ok, "ground-control failed:\n{gc_err}");
    let stranger = std::fs::read_to_string(&out)
        .unwrap_or_else(|e| panic!("no report from the stranger ({e}):\n{stranger_err}"));
    Run {
        report: serde_json::from_str(&report).unwrap(),
        stranger: serde_json::from_str(&stranger).unwrap(),
    }
}

#[test]
#[cfg(feature = "security")]
fn secured_the_loop_scores_as_unsecured_and_a_stranger_neither_commands_nor_reads() {
    let dir = tempfile::tempdir().unwrap();
    let ks = keystore(dir.path());
    let topics = |run: &Run| -> Vec<(String, u64)> {
        let received = run.stranger["received"].as_object().unwrap();
        assert_eq!(received.len(), 21, "5 UAVs × 4 topics, and /fleet/status");
        received
            .iter()
            .map(|(t, n)| (t.clone(), n.as_u64().unwrap()))
            .collect()
    };

    // Unsecured, the stranger reads the whole loop: the control that shows
    // its readers work.
    let open = loop_with_a_stranger(common::unique_domain(3), None, dir.path());
    for (topic, n) in topics(&open) {
        assert!(n > 0, "unsecured, the stranger read nothing on {topic}");
    }
    assert!(open.stranger["matched"].as_u64().unwrap() >= 16);

    // Secured: the same score and served users per epoch, and nothing read.
    let closed = loop_with_a_stranger(common::unique_domain(4), Some(&ks), dir.path());
    assert_eq!(closed.report["score"], open.report["score"]);
    assert_eq!(closed.report["served"], open.report["served"]);
    assert_eq!(closed.report["positions"], open.report["positions"]);
    assert_eq!(closed.report["commands"], open.report["commands"]);
    for (topic, n) in topics(&closed) {
        assert_eq!(n, 0, "secured, the stranger read {n} samples on {topic}");
    }
    assert_eq!(
        closed.stranger["matched"], 0,
        "the stranger matched a writer"
    );
}
