//! The shipped scenario files: all of docs/model.md's table load, start where
//! docs/model.md says, and the reference controllers behave on them.

use std::path::{Path, PathBuf};

use uavreg::control::hold::Hold;
use uavreg::control::optimum::{SearchConfig, static_optimum};
use uavreg::control::passive::Passive;
use uavreg::env::{Block, Env, Move, Status};
use uavreg::episode::run_episode;
use uavreg::measure::{episode_score, transition_gain};
use uavreg::model::{AccessModel, Evaluator, Point};
use uavreg::scenario::{CHAINS, Scenario, TABLE};

fn names() -> Vec<&'static str> {
    TABLE.iter().map(|e| e.name).collect()
}

fn path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("bringup/scenarios")
        .join(format!("{name}.toml"))
}

fn load(name: &str) -> Scenario {
    Scenario::load(&path(name)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_scenario_of_the_table_loads_with_its_layout() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("bringup/scenarios");
    let files = std::fs::read_dir(dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "toml")
        })
        .count();
    assert_eq!(files, names().len() + CHAINS.len());
    for name in names() {
        let s = load(name);
        assert_eq!(s.name(), name);
        let c = &s.config;
        let n: usize = name[name.len() - 1..].parse().unwrap();
        let joins = name.contains("join");
        assert_eq!(c.uavs.len(), n + usize::from(joins), "{name}");
        assert_eq!(c.crowd.len(), 100);
        assert_eq!(
            c.layout.block,
            if joins {
                Block::Altitude
            } else {
                Block::Energy
            },
            "{name}"
        );
        assert_eq!(c.layout.time, name.starts_with("dyn"), "{name}");
        assert_eq!(
            c.layout.dim(c.uavs.len()),
            3 * c.uavs.len() + usize::from(c.layout.time)
        );
    }
}

#[test]
fn all_scenarios_share_the_default_users_at_epoch_0() {
    let first = load("static-n3");
    for name in names() {
        assert_eq!(
            load(name).config.crowd.initial(),
            first.config.crowd.initial(),
            "{name}"
        );
    }
}

#[test]
fn static_and_join_scenarios_start_on_the_unit_circle() {
    for name in [
        "static-n3",
        "static-n4",
        "static-n5",
        "static-n6",
        "join-n3",
        "join-n4",
        "join-n5",
    ] {
        let s = load(name);
        for u in s.config.uavs.iter().filter(|u| u.launch.is_none()) {
            assert!(
                (u.pos.dist(Point::new(5.0, 5.0)) - 1.0).abs() < 1e-12,
                "{name}"
            );
        }
    }
}

#[test]
fn quit_and_dynamic_scenarios_start_at_the_static_optimum() {
    let cfg = SearchConfig {
        seed: 11,
        restarts: 6,
        iterations: 4000,
    };
    for name in [
        "quit-n4",
        "quit-n5",
        "quit-n6",
        "dyn-n4",
        "dyn-n5",
        "dyn-quit-n5",
        "dyn-join-n4",
    ] {
        let s = load(name);
        let c = &s.config;
        let access = AccessModel::new(&c.params);
        let start: Vec<Point> = c
            .uavs
            .iter()
            .filter(|u| u.launch.is_none())
            .map(|u| u.pos)
            .collect();
        let at_start = Evaluator::new().served(&access, &start, c.crowd.initial());
        // An independent, differently seeded search does not beat the start.
        let other = static_optimum(&access, c.crowd.initial(), start.len(), 10.0, &cfg, None);
        assert!(
            at_start >= other.served,
            "{name}: start {at_start} < {}",
            other.served
        );
    }
}

fn first_epoch(name: &str, uav: usize, status: Status) -> Option<u32> {
    let mut env = Env::new(load(name).config.clone());
    let n = env.uavs().len();
    while !env.is_done() {
        env.step(&vec![Move::HOVER; n]);
        if env.uavs()[uav].status == status {
            return Some(env.epoch());
        }
    }
    None
}

#[test]
fn lineup_changes_happen_when_model_md_says() {
    for name in ["quit-n4", "quit-n5", "quit-n6"] {
        assert_eq!(first_epoch(name, 0, Status::Quit), Some(20), "{name}");
    }
    for name in ["join-n3", "join-n4", "join-n5"] {
        let n = load(name).config.uavs.len();
        assert_eq!(
            first_epoch(name, n - 1, Status::Serving),
            Some(19),
            "{name}"
        );
    }
    assert_eq!(first_epoch("dyn-quit-n5", 0, Status::Quit), Some(16));
    assert_eq!(first_epoch("dyn-join-n4", 4, Status::Serving), Some(14));
}

#[test]
fn passive_reaction_beats_hold_after_the_quit_and_recovers() {
    let s = load("quit-n5");
    let p = &s.config.params;
    let mut env = Env::new(s.config.clone());
    let hold = run_episode(&mut env, &mut Hold);
    let passive = run_episode(&mut env, &mut Passive::default());
    assert_eq!(hold.changes, vec![20]);
    assert_eq!(passive.changes, vec![20]);
    assert!(hold.terminated_at.is_none() && passive.terminated_at.is_none());
    // Same until the quit: passive does not act before a change.
    assert_eq!(hold.served[..20], passive.served[..20]);
    assert_eq!(hold.frames[19], passive.frames[19]);
    // Then passive re-places the 4 and ends above hold.
    assert!(passive.served[100] > hold.served[100]);
    assert!(
        episode_score(&passive.served, p.beta, p.horizon)
            > episode_score(&hold.served, p.beta, p.horizon)
    );
    let g = transition_gain(
        &passive.served,
        &passive.changes,
        &hold.served,
        &hold.changes,
        p.beta,
    )
    .unwrap();
    assert_eq!(g.passive.change_epoch, 20);
    assert_eq!(g.controller.change_epoch, 20);
    assert!(
        g.gain < 0.0,
        "hold should lose to passive over the window: {g:?}"
    );
    let same = transition_gain(
        &passive.served,
        &passive.changes,
        &passive.served,
        &passive.changes,
        p.beta,
    )
    .unwrap();
    assert_eq!(same.gain, 0.0);
}

#[test]
fn passive_reaction_replans_at_each_user_snapshot_change() {
    let s = load("dyn-n4");
    let mut env = Env::new(s.config.clone());
    let mut passive = Passive::default();
    let ep = run_episode(&mut env, &mut passive);
    assert!(ep.terminated_at.is_none());
    // Epoch 0, then at 10, 20, 30, 70, 80, 90 the hot spots jump.
    assert_eq!(passive.replans(), 7);
    // It follows them: better than holding the snapshot-1 optimum.
    let hold = run_episode(&mut env, &mut Hold);
    assert!(
        ep.served[45] > hold.served[45],
        "{} vs {}",
        ep.served[45],
        hold.served[45]
    );
}

#[test]
fn the_planner_moves_before_the_change_and_beats_passive_over_the_window() {
    use uavreg::control::planner::Planner;
    let s = load("quit-n5");
    let p = &s.config.params;
    let mut env = Env::new(s.config.clone());
    let passive = run_episode(&mut env, &mut Passive::default());
    let planner = run_episode(&mut env, &mut Planner::new(2, SearchConfig::default()));
    // It holds the optimum until two epochs before the quit, then moves.
    assert_eq!(planner.frames[17], passive.frames[17]);
    assert_ne!(planner.frames[19][1].pos, passive.frames[19][1].pos);
    assert_eq!(planner.changes, vec![20]);
    let g = transition_gain(
        &passive.served,
        &passive.changes,
        &planner.served,
        &planner.changes,
        p.beta,
    )
    .unwrap();
    assert!(g.gain > 0.0, "{g:?}");
    // A joiner flies to its place while it climbs: join-n3 gains > 10%.
    let s = load("join-n3");
    let mut env = Env::new(s.config.clone());
    let passive = run_episode(&mut env, &mut Passive::default());
    let planner = run_episode(&mut env, &mut Planner::new(1, SearchConfig::default()));
    let joiner = |ep: &uavreg::episode::Episode, t: usize| ep.frames[t][3].pos;
    assert_eq!(joiner(&passive, 18), Point::new(5.0, 5.0));
    assert_ne!(joiner(&planner, 18), Point::new(5.0, 5.0));
    let g = transition_gain(
        &passive.served,
        &passive.changes,
        &planner.served,
        &planner.changes,
        s.config.params.beta,
    )
    .unwrap();
    assert!(g.gain > 0.10, "{g:?}");
}

#[test]
fn a_sweeping_quitter_lasts_longer_and_the_others_still_move_first() {
    use uavreg::control::planner::Planner;
    let s = load("quit-n5");
    let p = &s.config.params;
    let mut env = Env::new(s.config.clone());
    let passive = run_episode(&mut env, &mut Passive::default());
    let ep = run_episode(
        &mut env,
        &mut Planner::new(1, SearchConfig::default()).sweeping(),
    );
    // UAV 1 flies d_max every slot (7.48 instead of 10 unit·s): 350 → 150
    // takes 27 slots, not 20.
    assert_eq!(ep.changes, vec![27]);
    for t in 2..26 {
        let (a, b) = (ep.frames[t][0].pos, ep.frames[t + 1][0].pos);
        assert!(
            (a.dist(b) - p.d_max).abs() < 1e-9,
            "epoch {t}: UAV 1 sweeps"
        );
    }
    // It stays near its place: the sweep ends are d_max apart.
    assert!(ep.frames[10][0].pos.dist(ep.frames[12][0].pos) < 1e-9);
    // The others move in the slot before the quit (lead 1).
    assert!((1..5).any(|k| ep.frames[27][k].pos != ep.frames[26][k].pos));
    assert!((1..5).all(|k| ep.frames[26][k].pos == ep.frames[20][k].pos));
    let g = transition_gain(
        &passive.served,
        &passive.changes,
        &ep.served,
        &ep.changes,
        p.beta,
    )
    .unwrap();
    // The window holds both transitions (18..31): the sweeper's own drop at
    // 27 is charged, and it still gains (+7.9%; over passive's window alone,
    // 18..25, it was +27.8%).
    assert_eq!((g.from, g.to), (18, 31), "{g:?}");
    assert!(g.gain > 0.05, "{g:?}");
}

#[test]
fn chain_n5_changes_three_times_under_passive() {
    let s = load("chain-n5");
    let c = &s.config;
    assert_eq!(c.uavs.len(), 6);
    assert_eq!(c.uavs[0].energy, 350.0);
    assert_eq!(c.uavs[1].energy, 900.0);
    assert_eq!(c.uavs[5].launch, Some(41));
    let mut env = Env::new(c.clone());
    let ep = run_episode(&mut env, &mut Passive::new(SearchConfig::default()));
    // UAV 1 quits at 20, UAV 6 serves from 49 (41 + 8 slots of climb), UAV
    // 2 quits at about 75 (it also flew to its targets).
    assert_eq!(ep.changes.len(), 3, "{:?}", ep.changes);
    assert_eq!(ep.changes[..2], [20, 49]);
    assert!((74..=78).contains(&ep.changes[2]), "{:?}", ep.changes);
}
