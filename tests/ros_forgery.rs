//! A stranger on the loop's domain that forges what the fleet says
//! (tests/py/forger.py, Cyclone DDS): a `/clock` flood of sec = 0, a
//! `/fleet/status` of its own in the middle of a run, and a pose of uav2
//! far away, stamped an epoch ahead. Neither may change
//! the run: it ends as it always does, with the in-process run's served
//! users in every epoch.

mod common;

use std::ffi::OsStr;
use std::time::Duration;

use serde_json::Value;
use uavreg::control::trained::PolicyController;
use uavreg::env::Env;
use uavreg::episode::run_episode;
use uavreg::policy::Policy;
use uavreg::scenario::Scenario;

const SCENARIO: &str = "bringup/scenarios/quit-n5.toml";
const POLICY: &str = "policies/quit-n5.toml";

/// quit-n5 with 0.2 s epochs, stepped in real time (some 20 s), so that a
/// writer made mid-run is matched before the run ends.
const SLOW: &str = "slot_s = 0.2\nmax_move_time_s = 0.18\nspeed_kmh = 5000.0\n";

/// The quit-n5 loop on simulated time with `forger MODE` started first:
/// fleet_sim's run, ground_control's stderr and the forger's stdout. In
/// lockstep, or on `slow`'s 0.2 s epochs in real time.
fn loop_with_a_forger(
    slot: u16,
    mode: &str,
    slow: Option<&std::path::Path>,
) -> (Value, String, String) {
    let domain = common::unique_domain(slot);
    let forger = common::py_peer(domain, "forger.py", &[OsStr::new(mode), OsStr::new("40")])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let mut gc_args = vec!["ground-control", "--policy", POLICY, "--use-sim-time"];
    let mut fs_args = vec!["fleet-sim", "--json", "--quiet", "--scenario"];
    match slow {
        Some(file) => {
            gc_args.extend(["--epoch-period", "0.2"]);
            fs_args.extend([common::s(file), "--lockstep", "false"]);
        }
        None => fs_args.push(SCENARIO),
    }
    let gc = common::uavreg(domain, &gc_args).spawn().unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let fleet = common::uavreg(domain, &fs_args).spawn().unwrap();
    let end = common::end_loop(fleet, gc, Duration::from_secs(60));
    common::signal(&forger, 9);
    let (_, forged, _) = common::finish(forger, Duration::from_secs(10));
    assert!(end.ok, "fleet-sim failed:\n{}", end.err);
    assert!(end.gc_ok, "ground-control failed:\n{}", end.gc_err);
    (
        serde_json::from_str(end.out.trim()).unwrap(),
        end.gc_err,
        forged,
    )
}

/// The served users per epoch of the in-process run of `scenario`.
fn in_process(scenario: &std::path::Path) -> Vec<usize> {
    let s = Scenario::load(scenario).unwrap();
    let policy = Policy::load(&common::file(POLICY)).unwrap();
    let mut env = Env::new(s.config.clone());
    run_episode(&mut env, &mut PolicyController::new(policy)).served
}

#[test]
fn a_clock_flood_of_sec_zero_neither_stalls_nor_changes_the_run() {
    let (run, gc_err, _) = loop_with_a_forger(6, "clock", None);
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&common::file(SCENARIO)), "{gc_err}");
    assert!(!gc_err.contains("decided on the timeout"), "{gc_err}");
}

#[test]
fn a_stranger_s_fleet_status_mid_run_is_ignored_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let slow = common::quit_n5_with(dir.path(), "slow.toml", SLOW);
    let (run, gc_err, forged) = loop_with_a_forger(7, "status", Some(&slow));
    assert_eq!(forged.trim(), "forged 3", "the forger wrote its statuses");
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&slow), "{gc_err}");
    assert!(
        gc_err.contains("ignored /fleet/status (epoch 0)"),
        "{gc_err}"
    );
    assert!(!gc_err.contains("a new run"), "{gc_err}");
}

#[test]
fn a_stranger_s_pose_stamped_ahead_is_ignored_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let slow = common::quit_n5_with(dir.path(), "slow.toml", SLOW);
    let (run, gc_err, forged) = loop_with_a_forger(8, "pose", Some(&slow));
    assert_eq!(forged.trim(), "forged 3", "the forger wrote its poses");
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&slow), "{gc_err}");
    assert!(gc_err.contains("ignored a reading of uav2"), "{gc_err}");
}
