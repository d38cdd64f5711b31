//! ground_control's epoch logic without DDS (docs/ros.md, the epoch protocol
//! and bad input): what is decided when, bad readings dropped
//! with a warning, stale UAVs hovering, moves shortened at the area's edge.

use std::path::Path;

use uavreg::control::trained::PolicyController;
use uavreg::env::ActionDecoding;
use uavreg::policy::Policy;
use uavreg::policy::actor::{Actor, Normalization};
use uavreg::ros::ground_control::decide::{Decider, DeciderConfig, Ingest, Reading};
use uavreg::ros::msg::Time;

fn config(n: usize) -> DeciderConfig {
    DeciderConfig::defaults((1..=n).map(|k| format!("uav{k}")).collect())
}

fn quit_n5() -> Policy {
    Policy::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/blind-quit-n5.toml"
    )))
    .unwrap()
}

/// The blind quit-n5 test policy with its output layer replaced: every UAV flies west
/// (a_α = 0 → α = π) a full d_max, whatever the state.
/// The shipped quit-n5 policy with its last layer replaced by constant
/// outputs: (`first`, `second`) before tanh for every UAV, decoded with
/// `decoding`.
fn constant_policy(decoding: ActionDecoding, first: f32, second: f32) -> Policy {
    let mut p = quit_n5();
    p.meta.action.decoding = decoding;
    let last = p.weights.layers.last_mut().unwrap();
    last.weight.iter_mut().for_each(|w| *w = 0.0);
    let n = last.out / 2;
    for (i, b) in last.bias.iter_mut().enumerate() {
        *b = if i < n { first } else { second };
    }
    let norm = Normalization {
        mean: p.meta.normalization.mean.clone(),
        scale: p.meta.normalization.scale.clone(),
    };
    p.actor = Actor::new(&p.weights, &norm).unwrap();
    p
}

/// Every UAV flies west at full distance (cartesian: u = (−1, 0); tanh(20)
/// is 1 in f32).
fn west_policy() -> Policy {
    constant_policy(ActionDecoding::Cartesian, -20.0, 0.0)
}

#[test]
fn ground_control_decodes_with_the_policy_s_own_decoding() {
    // The same outputs (0, 1): polar flies west (α = π) at d_max, cartesian
    // north (u = (0, 1)) at d_max.
    for (decoding, want) in [
        (ActionDecoding::Polar, std::f64::consts::PI),
        (ActionDecoding::Cartesian, std::f64::consts::FRAC_PI_2),
    ] {
        let mut d = Decider::new(
            config(5),
            PolicyController::new(constant_policy(decoding, 0.0, 20.0)),
        )
        .unwrap();
        for k in 0..5 {
            feed(&mut d, k, 0, 500.0, 500.0);
        }
        let dec = d.decide(0).unwrap();
        for c in &dec.commands {
            assert!((c.direction - want).abs() < 1e-6, "{decoding:?}: {c:?}");
            assert!((c.distance - 100.0).abs() < 1e-3, "{decoding:?}: {c:?}");
        }
    }
}

fn at(t: u32) -> Option<Time> {
    Some(Time::from_secs(f64::from(t) * 10.0))
}

/// All three readings of `uav` for epoch `t` at (x, y) metres.
fn feed(d: &mut Decider, uav: usize, t: u32, x: f64, y: f64) {
    d.ingest(uav, at(t), Reading::Pose { x, y, z: 300.0 })
        .unwrap();
    d.ingest(uav, at(t), Reading::Battery { percentage: 0.9 })
        .unwrap();
    d.ingest(uav, None, Reading::Altitude { metres: 300.0 })
        .unwrap();
}

#[test]
fn an_epoch_is_decided_once_every_uav_has_all_three_states() {
    let mut d = Decider::new(config(5), PolicyController::new(quit_n5())).unwrap();
    for k in 0..4 {
        feed(&mut d, k, 0, 100.0 + 150.0 * k as f64, 500.0);
        assert!(!d.ready(0), "not before UAV 5");
    }
    d.ingest(
        4,
        at(0),
        Reading::Pose {
            x: 900.0,
            y: 900.0,
            z: 300.0,
        },
    )
    .unwrap();
    d.ingest(4, at(0), Reading::Battery { percentage: 1.0 })
        .unwrap();
    assert!(!d.ready(0), "not before UAV 5's altitude");
    d.ingest(4, None, Reading::Altitude { metres: 300.0 })
        .unwrap();
    assert!(d.ready(0));
    let dec = d.decide(0).unwrap();
    assert_eq!(dec.commands.len(), 5);
    for c in &dec.commands {
        assert_eq!(c.epoch, 0);
        assert_eq!(c.header.frame_id, "map");
        assert!((0.0..std::f64::consts::TAU).contains(&c.direction));
        assert!((0.0..=100.0).contains(&c.distance));
    }
    // Once per epoch: a late state brings no second command.
    feed(&mut d, 0, 0, 120.0, 500.0);
    assert!(!d.ready(0));
    assert!(d.decide(0).is_none());
    // The states of epoch 1 (stamped 10 s) make epoch 1 ready.
    for k in 0..5 {
        feed(&mut d, k, 1, 100.0 + 150.0 * k as f64, 500.0);
    }
    assert!(d.ready(1));
    assert_eq!(d.decide(1).unwrap().epoch, 1);
}

#[test]
fn bad_readings_are_dropped_with_a_warning_and_the_last_good_state_kept() {
    let mut d = Decider::new(config(5), PolicyController::new(quit_n5())).unwrap();
    for k in 0..5 {
        feed(&mut d, k, 0, 100.0 * (k + 1) as f64, 400.0);
    }
    let reference = d.clone().decide(0).unwrap();
    let bad = [
        Reading::Pose {
            x: f64::NAN,
            y: 1.0,
            z: 300.0,
        },
        Reading::Pose {
            x: f64::INFINITY,
            y: 1.0,
            z: 300.0,
        },
        Reading::Pose {
            x: -5.0,
            y: 1.0,
            z: 300.0,
        },
        Reading::Pose {
            x: 5.0,
            y: 1000.5,
            z: 300.0,
        },
        Reading::Pose {
            x: 5.0,
            y: 5.0,
            z: -1.0,
        },
        Reading::Battery {
            percentage: f32::NAN,
        },
        Reading::Battery { percentage: 1.5 },
        Reading::Battery { percentage: -0.1 },
        Reading::Altitude { metres: f64::NAN },
        Reading::Altitude { metres: -3.0 },
        Reading::Altitude { metres: 1e9 },
    ];
    for r in bad {
        let w = d.ingest(0, at(0), r).unwrap_err().message;
        assert!(w.starts_with("dropped uav1/"), "{w}");
        assert!(!w.contains('\n'));
    }
    let bad_stamp = Time {
        sec: 0,
        nanosec: 2_000_000_000,
    };
    assert!(
        d.ingest(0, Some(bad_stamp), Reading::Battery { percentage: 0.5 })
            .is_err()
    );
    // Nothing changed: the decision is the one before the bad readings.
    assert_eq!(d.decide(0).unwrap(), reference);
}

#[test]
fn older_readings_do_not_replace_newer_ones() {
    let mut d = Decider::new(config(5), PolicyController::new(quit_n5())).unwrap();
    feed(&mut d, 0, 2, 100.0, 100.0);
    assert_eq!(
        d.ingest(
            0,
            at(1),
            Reading::Pose {
                x: 900.0,
                y: 900.0,
                z: 300.0
            }
        ),
        Ok(Ingest::Old)
    );
}

#[test]
fn a_silent_uav_hovers_after_stale_after_epochs() {
    let mut d = Decider::new(config(5), PolicyController::new(west_policy())).unwrap();
    for t in 0..6 {
        for k in 0..5 {
            if k == 2 && t >= 1 {
                continue; // UAV 3 falls silent after epoch 0
            }
            feed(&mut d, k, t, 500.0, 100.0 * (k + 1) as f64);
        }
        let stale = d.is_stale(2, t);
        // Silent at epochs 1, 2: waits (decided on the timeout by the node);
        // from epoch 3 on (3 epochs without a good state) it is stale.
        assert_eq!(stale, t >= 3, "epoch {t}");
        assert_eq!(d.ready(t), t == 0 || t >= 3, "epoch {t}");
        let dec = d.decide(t).unwrap();
        let cmd = &dec.commands[2];
        if t >= 3 {
            assert_eq!(dec.stale, vec![2]);
            assert_eq!(cmd.distance, 0.0, "stale UAV hovers");
        } else {
            assert!(dec.stale.is_empty());
            assert!(cmd.distance > 99.0, "the west policy flies 1 unit");
        }
        for (k, c) in dec.commands.iter().enumerate() {
            if k != 2 {
                assert!(c.distance > 99.0);
            }
        }
    }
    // Heard again: it flies again.
    feed(&mut d, 2, 6, 500.0, 300.0);
    assert!(!d.is_stale(2, 6));
}

#[test]
fn commands_are_shortened_at_the_area_edge() {
    let mut d = Decider::new(config(5), PolicyController::new(west_policy())).unwrap();
    let xs = [30.0, 100.0, 0.0, 500.0, 999.0];
    for (k, x) in xs.iter().enumerate() {
        feed(&mut d, k, 0, *x, 500.0);
    }
    let dec = d.decide(0).unwrap();
    let dist: Vec<f64> = dec.commands.iter().map(|c| c.distance).collect();
    assert!((dist[0] - 30.0).abs() < 1e-6, "{dist:?}");
    assert!((dist[1] - 100.0).abs() < 1e-6);
    assert!(dist[2].abs() < 1e-6);
    assert!((dist[3] - 100.0).abs() < 1e-6);
    assert_eq!(dec.shortened, vec![0, 2]);
    for c in &dec.commands {
        assert!((c.direction - std::f64::consts::PI).abs() < 1e-6);
    }
}

#[test]
fn a_policy_for_another_fleet_is_refused_in_one_line() {
    let e = Decider::new(config(4), PolicyController::new(quit_n5()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("drives 5 UAVs but the fleet has 4"), "{e}");
    assert!(!e.contains('\n'));
}

mod fleet {
    use uavreg::ros::fleet_sim::fleet::{CommandOutcome, Fleet};
    use uavreg::ros::msg::{Header, MoveCommand, Time};
    use uavreg::scenario::Scenario;

    fn cmd(epoch: u32, direction: f64, distance: f64) -> MoveCommand {
        MoveCommand {
            header: Header::map(Time::default()),
            epoch,
            direction,
            distance,
        }
    }

    #[test]
    fn fleet_sim_takes_one_good_command_per_uav_and_epoch() {
        let s = Scenario::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/bringup/scenarios/quit-n5.toml"
        )))
        .unwrap();
        let mut f = Fleet::new(s.config.clone());
        let m = f.messages();
        assert_eq!(m.poses.len(), 5);
        assert_eq!(m.status.uav_names[0], "uav1");
        assert_eq!(m.status.uav_status, vec![2; 5]);
        assert!((m.batteries[0].percentage - 350.0 / 2000.0).abs() < 1e-6);
        assert!(m.batteries[0].voltage.is_nan() && m.batteries[0].present);
        let x0 = m.poses[1].pose.position.x;
        assert!(matches!(
            f.command(0, &cmd(1, 0.0, 10.0)),
            CommandOutcome::OtherEpoch(1)
        ));
        assert!(matches!(
            f.command(0, &cmd(0, f64::NAN, 10.0)),
            CommandOutcome::Invalid(_)
        ));
        assert!(matches!(
            f.command(0, &cmd(0, 0.0, 150.0)),
            CommandOutcome::Invalid(_)
        ));
        assert!(matches!(
            f.command(0, &cmd(0, 0.0, -1.0)),
            CommandOutcome::Invalid(_)
        ));
        assert!(!f.all_commanded());
        // UAV 2 flies 50 m east; the others have no command and hover.
        assert_eq!(f.command(1, &cmd(0, 0.0, 50.0)), CommandOutcome::Accepted);
        assert_eq!(f.command(1, &cmd(0, 3.0, 90.0)), CommandOutcome::Duplicate);
        f.step();
        let m = f.messages();
        assert_eq!(m.epoch, 1);
        assert_eq!(
            m.status.header.stamp,
            Time {
                sec: 10,
                nanosec: 0
            }
        );
        assert!((m.poses[1].pose.position.x - (x0 + 50.0)).abs() < 1e-9);
        assert_eq!(f.summary().commands, vec![1]);
        assert_eq!(f.summary().served.len(), 2);
    }
}

#[test]
fn a_new_run_from_epoch_zero_is_recognised() {
    let mut d = Decider::new(config(5), PolicyController::new(quit_n5())).unwrap();
    for t in 0..10 {
        for k in 0..5 {
            feed(&mut d, k, t, 100.0 * (k + 1) as f64, 500.0);
        }
        assert!(d.decide(t).is_some());
    }
    assert!(!d.is_time_jump_back(8), "a late state is not a new run");
    assert!(d.is_time_jump_back(0));
    d.restart();
    for k in 0..5 {
        feed(&mut d, k, 0, 100.0 * (k + 1) as f64, 500.0);
    }
    assert!(d.ready(0));
    assert_eq!(d.decide(0).unwrap().epoch, 0);
}

#[test]
fn readings_back_in_time_restart_only_when_they_come_epochs_in_a_row() {
    use uavreg::ros::ground_control::decide::Back;
    let mut d = Decider::new(config(5), PolicyController::new(quit_n5())).unwrap();
    for t in 0..10 {
        for k in 0..5 {
            feed(&mut d, k, t, 100.0 * (k + 1) as f64, 500.0);
        }
        assert!(d.decide(t).is_some());
    }
    // Late by less than stale_after (3): no time jump at all.
    assert_eq!(d.back_in_time(8), Back::No);
    // One stream going backwards while the run goes on never restarts it.
    for e in 0..20 {
        assert_eq!(d.back_in_time(e % 5), Back::Dropped, "epoch {e}");
        assert_eq!(d.back_in_time(10), Back::No);
    }
    // A forged stamp repeated forever is one epoch, not a row.
    for _ in 0..10 {
        assert_eq!(d.back_in_time(4), Back::Dropped);
    }
    assert_eq!(d.back_in_time(10), Back::No);
    // A restarted run: epochs 0, 1, 2 in a row (several readings each).
    assert_eq!(d.back_in_time(0), Back::Dropped);
    assert_eq!(d.back_in_time(0), Back::Dropped);
    assert_eq!(d.back_in_time(1), Back::Dropped);
    assert_eq!(d.back_in_time(2), Back::Restart);
}
