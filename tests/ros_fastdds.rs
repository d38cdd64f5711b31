//! The nodes against a Fast DDS peer (eProsima Fast DDS 2.9, the DDS under
//! rmw_fastrtps, the default middleware of Humble and Jazzy):
//! tests/fastdds/fastdds_peer.cpp, built by bringup/fastdds-peer.sh.
//!
//! It reads every command of the headless quit-n5 loop and sees one type on
//! `/clock`, and it plays the fleet with reliable and with best-effort state
//! writers and gets every command.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// The Fast DDS peer, built once (the tests run in parallel threads).
/// `None` where it cannot be built (Debian's Fast DDS is installed through
/// apt, as root) and `UAVREG_REQUIRE_PEERS` is unset: the light
/// `cargo test --release` then skips these tests with a line, while
/// bringup/test.sh, which sets it, fails.
fn peer() -> Option<std::path::PathBuf> {
    static PEER: std::sync::OnceLock<Result<std::path::PathBuf, String>> =
        std::sync::OnceLock::new();
    let built = PEER.get_or_init(|| {
        let out = Command::new("bash")
            .arg(common::file("bringup/fastdds-peer.sh"))
            .current_dir(common::root())
            .output()
            .expect("bash");
        if out.status.success() {
            Ok(std::path::PathBuf::from(
                String::from_utf8_lossy(&out.stdout).trim().to_string(),
            ))
        } else {
            Err(String::from_utf8_lossy(&out.stderr).trim().to_string())
        }
    });
    match built {
        Ok(p) => Some(p.clone()),
        Err(e) if std::env::var_os("UAVREG_REQUIRE_PEERS").is_some() => {
            panic!("bringup/fastdds-peer.sh: {e}")
        }
        Err(e) => {
            eprintln!("skipped: no Fast DDS peer ({e}); bringup/test.sh sets it up");
            None
        }
    }
}

#[test]
fn a_fastdds_reader_gets_every_command_and_sees_one_type_on_clock() {
    let domain = common::unique_domain(0);
    let Some(peer) = peer() else { return };
    let mut listener = Command::new(&peer)
        .args(["listen", "5", "60", "101"])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let gc = common::quit_n5_control(domain, &["--use-sim-time"])
        .spawn()
        .unwrap();
    // The run starts once the peer has matched every command writer:
    // fleet_sim waits for ground_control only.
    let mut lines = BufReader::new(listener.stderr.take().unwrap()).lines();
    let t0 = Instant::now();
    loop {
        let line = lines
            .next()
            .expect("the peer says when it matched")
            .unwrap();
        if line.starts_with("matched") {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "no match: {line}");
    }
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            "bringup/scenarios/quit-n5.toml",
            "--quiet",
        ],
    )
    .output()
    .unwrap();
    assert!(
        fleet.status.success(),
        "{}",
        String::from_utf8_lossy(&fleet.stderr)
    );
    let out = listener.wait_with_output().unwrap();
    common::signal(&gc, 2);
    let _ = gc.wait_with_output();
    let got: Value = serde_json::from_slice(&out.stdout).unwrap();
    // Epochs 0..=100: one command per UAV each.
    assert_eq!(
        got["commands"],
        serde_json::json!([101, 101, 101, 101, 101])
    );
    assert_eq!(
        got["clock_types"],
        serde_json::json!(["rosgraph_msgs::msg::dds_::Clock_"])
    );
}

#[test]
fn a_fastdds_fleet_with_reliable_or_best_effort_writers_gets_every_command() {
    // Built before any node starts: a failed build leaves no node behind.
    let Some(peer) = peer() else { return };
    for (i, mode) in ["reliable", "best_effort"].into_iter().enumerate() {
        let domain = common::unique_domain(1 + i as u16);
        let gc = common::blind_quit_n5_control(domain, &[]).spawn().unwrap();
        let out = Command::new(&peer)
            .args(["fleet", "5", "4", mode])
            .env("ROS_DOMAIN_ID", domain.to_string())
            .output()
            .unwrap();
        common::signal(&gc, 2);
        let gc = gc.wait_with_output().unwrap();
        assert!(out.status.success(), "{mode}");
        let got: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(
            got["commands"],
            serde_json::json!(vec![vec![1; 5]; 4]),
            "{mode}: {}",
            String::from_utf8_lossy(&gc.stderr)
        );
    }
}

#[test]
fn on_wall_time_ground_control_does_not_read_clock() {
    // As rclcpp: /clock is read only with use_sim_time. The Fast DDS peer
    // matches ground_control's command writers (so discovery is done) and
    // sees nothing on /clock.
    let domain = common::unique_domain(3);
    let Some(peer) = peer() else { return };
    let gc = common::quit_n5_control(domain, &[]).spawn().unwrap();
    let out = Command::new(&peer)
        .args(["listen", "5", "4", "1"])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .output()
        .unwrap();
    common::signal(&gc, 2);
    let _ = gc.wait_with_output();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("matched"), "{err}");
    let got: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(got["clock_types"], serde_json::json!([]));
}
