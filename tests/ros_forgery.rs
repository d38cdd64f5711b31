//! A stranger on the loop's domain (Cyclone DDS) that forges what the
//! fleet says (tests/py/forger.py): a `/clock` flood of sec = 0, a
//! `/fleet/status` of its own in the middle of a run or from before the
//! fleet, a pose of uav2 far away stamped an epoch ahead, bursts of poses
//! stamped back, a silent status writer there before the fleet; or
//! that floods every `/uavK/cmd` before the fleet starts
//! (tests/py/stranger.py), or that joins and leaves as fifty participants.
//! None may change the run: it ends as it always does, with the in-process
//! run's served users in every epoch. And two
//! fleet_sims started close together: the newer one stops.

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
) -> (Value, String, String, String) {
    let domain = common::unique_domain(slot);
    let (peer, args): (&str, Vec<&OsStr>) = match mode {
        // Every /uavK/cmd flooded with full speed to the area's corner.
        "cmd" => (
            "stranger.py",
            vec![
                OsStr::new("uav1,uav2,uav3,uav4,uav5"),
                OsStr::new("40"),
                OsStr::new("/dev/null"),
            ],
        ),
        _ => ("forger.py", vec![OsStr::new(mode), OsStr::new("40")]),
    };
    let forger = common::py_peer(domain, peer, &args)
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
    // Time for the forger to read ground_control's last words.
    std::thread::sleep(Duration::from_millis(500));
    common::signal(&forger, 9);
    let (_, forged, _) = common::finish(forger, Duration::from_secs(10));
    assert!(end.ok, "fleet-sim failed:\n{}", end.err);
    assert!(end.gc_ok, "ground-control failed:\n{}", end.gc_err);
    (
        serde_json::from_str(end.out.trim()).unwrap(),
        end.gc_err,
        forged,
        end.err,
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
    let (run, gc_err, forged, _) = loop_with_a_forger(6, "clock", None);
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&common::file(SCENARIO)), "{gc_err}");
    assert!(!gc_err.contains("decided on the timeout"), "{gc_err}");
    // Time from one clock: ground_control's last line is stamped with the
    // fleet's time at its last epoch (100 × 10 s), not the forger's 0.
    let last = forged
        .lines()
        .rfind(|l| l.starts_with("gc-log ") && l.contains("stopped ("))
        .unwrap_or_else(|| panic!("the forger read no last line of ground_control's:\n{forged}"));
    let stamp: f64 = last.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(stamp >= 990.0, "ground_control's clock at its end: {last}");
}

#[test]
fn a_stranger_s_fleet_status_mid_run_is_ignored_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let slow = common::quit_n5_with(dir.path(), "slow.toml", SLOW);
    let (run, gc_err, forged, _) = loop_with_a_forger(7, "status", Some(&slow));
    assert_eq!(forged.trim(), "forged 3", "the forger wrote its statuses");
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&slow), "{gc_err}");
    assert!(
        gc_err.contains("ignored /fleet/status (epoch 0)"),
        "{gc_err}"
    );
    assert!(!gc_err.contains("a new run, starting over"), "{gc_err}");
}

#[test]
fn a_stranger_s_pose_stamped_ahead_is_ignored_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let slow = common::quit_n5_with(dir.path(), "slow.toml", SLOW);
    let (run, gc_err, forged, _) = loop_with_a_forger(8, "pose", Some(&slow));
    assert_eq!(forged.trim(), "forged 3", "the forger wrote its poses");
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&slow), "{gc_err}");
    assert!(gc_err.contains("ignored a reading of uav2"), "{gc_err}");
}

#[test]
fn a_command_flood_from_before_the_fleet_never_moves_it() {
    // The stranger floods every /uavK/cmd while ground_control waits; then
    // fleet_sim starts. It takes commands only from /ground_control.
    let (run, gc_err, _, fleet_err) = loop_with_a_forger(9, "cmd", None);
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&common::file(SCENARIO)), "{fleet_err}");
    assert!(
        fleet_err.contains("is not a writer of the node /ground_control"),
        "the stranger's commands were not seen: {fleet_err}\n{gc_err}"
    );
}

#[test]
fn a_stranger_s_status_writer_does_not_keep_the_fleet_from_starting() {
    let (run, gc_err, _, fleet_err) = loop_with_a_forger(10, "status-writer", None);
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&common::file(SCENARIO)), "{gc_err}");
    assert!(
        fleet_err.contains("announces no ROS 2 node (not a fleet"),
        "{fleet_err}"
    );
}

#[test]
fn of_two_fleet_sims_started_close_together_the_newer_one_stops() {
    let dir = tempfile::tempdir().unwrap();
    let fast = common::quit_n5_with(
        dir.path(),
        "fast.toml",
        "slot_s = 0.5\nmax_move_time_s = 0.45\nspeed_kmh = 2000.0\nhorizon = 20\n",
    );
    for (slot, spacing_ms) in [(11, 0), (12, 100), (13, 300)] {
        let domain = common::unique_domain(slot);
        let fleet = || {
            common::uavreg(
                domain,
                &[
                    "fleet-sim",
                    "--scenario",
                    common::s(&fast),
                    "--lockstep",
                    "false",
                    "--wait-for-control",
                    "1",
                    "--quiet",
                ],
            )
            .spawn()
            .unwrap()
        };
        let older = fleet();
        std::thread::sleep(Duration::from_millis(spacing_ms));
        let newer = fleet();
        let (newer_ok, _, newer_err) = common::finish(newer, Duration::from_secs(40));
        let (older_ok, _, older_err) = common::finish(older, Duration::from_secs(40));
        let stops = |err: &str| err.contains("this newer one stops before epoch 0");
        if spacing_ms == 0 {
            // Started together: which is newer is the clock's call, but
            // one goes on and one stops.
            assert!(
                newer_ok != older_ok && (stops(&newer_err) || stops(&older_err)),
                "started together, not exactly one fleet_sim stopped:\n{older_err}\n--\n{newer_err}"
            );
            continue;
        }
        assert!(
            !newer_ok && stops(&newer_err),
            "{spacing_ms} ms apart, the newer fleet_sim did not stop:\n{newer_err}"
        );
        assert!(
            older_ok,
            "{spacing_ms} ms apart, the older fleet_sim stopped:\n{older_err}"
        );
    }
}

#[test]
fn a_stranger_s_status_from_before_the_fleet_binds_nothing() {
    // Its statuses (UAVs [x]) come first and all through the run; the
    // controller binds to /fleet_sim's writer alone.
    let (run, gc_err, forged, _) = loop_with_a_forger(14, "status-first", None);
    assert_eq!(forged.trim(), "forged 3", "the forger wrote its statuses");
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&common::file(SCENARIO)), "{gc_err}");
    assert!(
        gc_err.contains("not a writer of the node /fleet_sim on the graph"),
        "{gc_err}"
    );
}

#[test]
fn bursts_of_back_stamped_poses_never_restart_the_run() {
    // Three uav2 poses stamped five epochs back after every status: a
    // stream going backwards, which is what a restarted fleet looks like.
    let dir = tempfile::tempdir().unwrap();
    let slow = common::quit_n5_with(dir.path(), "slow.toml", SLOW);
    let (run, gc_err, forged, _) = loop_with_a_forger(15, "backstamp", Some(&slow));
    assert_eq!(forged.trim(), "forged 3", "the forger wrote its poses");
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&slow), "{gc_err}");
    assert!(!gc_err.contains("a new run, starting over"), "{gc_err}");
    assert!(gc_err.contains("ignored a reading of uav2"), "{gc_err}");
}

#[test]
fn participants_joining_and_leaving_drop_no_reading() {
    // Fifty Cyclone DDS participants alive at a time, a new one every
    // 40 ms and the oldest leaving, each with a /clock reader: the graph's
    // churn must not hold the clock back so far that good readings are
    // dropped as ahead of it, and the run is the in-process one.
    let (run, gc_err, forged, _) = loop_with_a_forger(16, "churn", None);
    assert_eq!(forged.trim(), "forged 50", "the churn started");
    let served: Vec<usize> = serde_json::from_value(run["served"].clone()).unwrap();
    assert_eq!(served, in_process(&common::file(SCENARIO)), "{gc_err}");
    assert!(!gc_err.contains("ahead of the clock"), "{gc_err}");
    assert!(!gc_err.contains("decided on the timeout"), "{gc_err}");
}
