//! The model's numbers checked against values computed by hand (issue 2's
//! list), through the public API.

use std::path::Path;

use uavreg::env::{Env, Move, Status};
use uavreg::model::access::rb_need;
use uavreg::model::channel::{channel_gain, coverage_radius, distance_3d_m, path_loss_db, sinr};
use uavreg::model::energy::EnergyModel;
use uavreg::model::{AccessModel, Evaluator, Params, Point};
use uavreg::scenario::Scenario;

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("bringup/scenarios")
        .join(format!("{name}.toml"));
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn hover_all(env: &Env) -> Vec<Move> {
    vec![Move::HOVER; env.uavs().len()]
}

#[test]
fn coverage_radius_is_1_7320508_units() {
    // H·tan(θ/2) = 3·tan(30°) = √3.
    assert!((coverage_radius(3.0, 60.0) - 1.7320508).abs() < 5e-8);
}

#[test]
fn path_loss_at_300_m() {
    // 4π·2e9·300 / 299792458 = 25150.6; 20·log10 of it = 88.0108 dB; + η = 1 dB.
    let pl = path_loss_db(300.0, 2.0e9, 299_792_458.0, 1.0);
    assert!((pl - 89.0108).abs() < 1e-4, "PL = {pl}");
    assert_eq!(distance_3d_m(0.0, 3.0, 100.0), 300.0);
    // G = 10^(-89.0108/20) = 3.5437e-5.
    assert!((channel_gain(pl) - 3.5437e-5).abs() < 1e-9);
}

#[test]
fn a_lone_uav_over_a_lone_user_needs_one_rb() {
    // SNR = 10^-4.95 · 3.5437e-5 / 10^-17.4 = 9.988e7: 26.6 bit/s/Hz, one RB.
    let pl = path_loss_db(300.0, 2.0e9, 299_792_458.0, 1.0);
    let q = sinr(10f64.powf(-4.95), channel_gain(pl), 10f64.powf(-17.4), 0.0);
    assert!((q / 9.988e7 - 1.0).abs() < 1e-3, "SNR {q}");
    assert_eq!(rb_need(q, 250e3, 180e3), 1.0);
    let access = AccessModel::new(&Params::default());
    let mut e = Evaluator::new();
    let mut assoc = Vec::new();
    let n = e.associate(
        &access,
        &[Point::new(5.0, 5.0)],
        &[Point::new(5.0, 5.0)],
        &mut assoc,
    );
    assert_eq!((n, assoc), (1, vec![Some(0)]));
}

#[test]
fn a_user_in_two_overlapping_disks_needs_two_rbs() {
    // Midway between UAVs 2 units apart: equal gains, SINR ≈ 1, 1 bit/s/Hz,
    // 180 kbit/s per RB < 250 kbit/s: 2 RBs.
    let pl = path_loss_db(distance_3d_m(1.0, 3.0, 100.0), 2.0e9, 299_792_458.0, 1.0);
    let g = channel_gain(pl);
    let q = sinr(10f64.powf(-4.95), g, 10f64.powf(-17.4), g);
    assert!((q - 1.0).abs() < 1e-6);
    assert_eq!(rb_need(q, 250e3, 180e3), 2.0);
    // So 13 users there fill one UAV (12 × 2 = 24 RBs) and spill to the other.
    let access = AccessModel::new(&Params::default());
    let users = vec![Point::new(5.0, 5.0); 13];
    let mut assoc = Vec::new();
    let uavs = [Point::new(4.0, 5.0), Point::new(6.0, 5.0)];
    assert_eq!(
        Evaluator::new().associate(&access, &uavs, &users, &mut assoc),
        13
    );
    assert_eq!(assoc.iter().filter(|a| **a == Some(0)).count(), 12);
    assert_eq!(assoc.iter().filter(|a| **a == Some(1)).count(), 1);
}

#[test]
fn a_uav_serves_at_most_25_single_rb_users() {
    let access = AccessModel::new(&Params::default());
    let users: Vec<Point> = (0..40)
        .map(|i| Point::new(5.0 + 0.02 * i as f64, 5.0))
        .collect();
    let mut assoc = Vec::new();
    let n = Evaluator::new().associate(&access, &[Point::new(5.0, 5.0)], &users, &mut assoc);
    assert_eq!(n, 25);
    // The greedy order takes the best SINR first: the 25 nearest.
    assert!(assoc[..25].iter().all(|a| *a == Some(0)));
    assert!(assoc[25..].iter().all(Option::is_none));
}

#[test]
fn slot_energy_hover_10_full_move_7_5089() {
    let e = EnergyModel::new(&Params::default());
    assert!((e.power_unit_w - 9.428).abs() < 1e-3);
    assert!((e.slot(0.0) - 10.0).abs() < 1e-12);
    // 0.72321 · 9 s + 1 · 1 s.
    assert!((e.slot(1.0) - 7.5089).abs() < 1e-4, "{}", e.slot(1.0));
}

#[test]
fn the_joiner_of_join_n4_serves_from_epoch_19() {
    let s = scenario("join-n4");
    let mut env = Env::new(s.config.clone());
    assert_eq!(env.uavs()[4].status, Status::Waiting);
    let mut first_serving = None;
    let mut ascending_at = None;
    while !env.is_done() {
        let moves = hover_all(&env);
        let step = env.step(&moves);
        let joiner = env.uavs()[4];
        if joiner.status == Status::Ascending && ascending_at.is_none() {
            ascending_at = Some(env.epoch());
        }
        if joiner.status == Status::Serving && first_serving.is_none() {
            first_serving = Some(env.epoch());
            assert!(step.lineup_changed);
            assert_eq!(joiner.altitude, 3.0);
        }
    }
    assert_eq!(ascending_at, Some(11));
    assert_eq!(first_serving, Some(19));
}

#[test]
fn uav_1_of_quit_n5_quits_at_epoch_20_when_hovering() {
    let s = scenario("quit-n5");
    let mut env = Env::new(s.config.clone());
    let mut quit_at = None;
    for _ in 0..30 {
        let moves = hover_all(&env);
        let step = env.step(&moves);
        if env.uavs()[0].status == Status::Quit && quit_at.is_none() {
            quit_at = Some(env.epoch());
            assert!(step.lineup_changed);
            // 350 − 20 · 10 = 150 = E_Thre.
            assert!((env.uavs()[0].energy - 150.0).abs() < 1e-9);
        }
    }
    assert_eq!(quit_at, Some(20));
    // Frozen from then on.
    let frozen = env.uavs()[0];
    env.step(
        &[Move {
            direction: 0.0,
            distance: 1.0,
        }; 5],
    );
    assert_eq!(env.uavs()[0], frozen);
}

#[test]
fn a_move_past_the_boundary_is_cancelled_and_terminates() {
    let s = scenario("static-n3");
    let mut env = Env::new(s.config.clone());
    let before = env.uavs().to_vec();
    // UAV 1 sits at (6, 5): 4.5 units east would leave the area; the others
    // make a legal move.
    let mut moves = vec![
        Move {
            direction: 0.0,
            distance: 0.5
        };
        3
    ];
    for _ in 0..8 {
        let step = env.step(&moves);
        assert!(!step.terminated);
    }
    let at = env.uavs()[0].pos;
    assert!((at.x - 10.0).abs() < 1e-9 && (at.x - before[0].pos.x - 4.0).abs() < 1e-9);
    moves[1] = Move {
        direction: std::f64::consts::PI,
        distance: 0.5,
    };
    let e1 = env.uavs()[0].energy;
    let step = env.step(&moves);
    assert!(step.terminated);
    assert!(env.is_done());
    // Cancelled: stayed put and hovered (10 unit·s); the legal move happened.
    assert_eq!(env.uavs()[0].pos, at);
    assert!((e1 - env.uavs()[0].energy - 10.0).abs() < 1e-12);
    assert!(env.uavs()[1].pos.x < before[1].pos.x + 3.6);
}
