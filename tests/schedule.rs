//! Policy schedules: the slot mapping on hand-made fleets, the stage
//! switches on chain-n5, and the schedule file's one-line errors.

use std::path::{Path, PathBuf};

use uavreg::control::schedule::{Member, Runner, ScheduleController};
use uavreg::env::{Env, Status, default_names};
use uavreg::episode::run_episode;
use uavreg::measure::episode_score;
use uavreg::model::Point;
use uavreg::policy::{Schedule, Until};
use uavreg::scenario::Scenario;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A schedule file written in `dir` whose stages name shipped policies by
/// absolute path.
fn write_schedule(dir: &Path, scenario: &str, stages: &[(&str, &str, &str)]) -> PathBuf {
    let r = root();
    let mut t = format!(
        "format = \"uavreg-schedule/1\"\nname = \"t\"\nscenario = \"{}\"\n",
        r.join(scenario).display()
    );
    for (policy, trained_on, until) in stages {
        t.push_str(&format!(
            "\n[[stages]]\npolicy = \"{}\"\ntrained_on = \"{}\"\nuntil = \"{until}\"\n",
            r.join(policy).display(),
            r.join(trained_on).display()
        ));
    }
    let path = dir.join("t.schedule.toml");
    std::fs::write(&path, t).unwrap();
    path
}

fn member(x: f64, y: f64, energy: f64, status: Status) -> Member {
    Member {
        pos: Point::new(x, y),
        energy,
        altitude: if status == Status::Waiting { 0.0 } else { 3.0 },
        status,
    }
}

const QUIT: (&str, &str, &str) = (
    "policies/quit-n5.toml",
    "bringup/scenarios/quit-n5.toml",
    "quit",
);
const JOIN: (&str, &str, &str) = (
    "policies/join-n4.toml",
    "bringup/scenarios/join-n4.toml",
    "join",
);

#[test]
fn the_quitter_slot_takes_the_lowest_battery_and_the_rest_go_by_distance() {
    let dir = tempfile::tempdir().unwrap();
    let s = Schedule::load(&write_schedule(
        dir.path(),
        "bringup/scenarios/quit-n5.toml",
        &[QUIT],
    ))
    .unwrap();
    let stage = &s.stages[0];
    assert_eq!(stage.quitter, Some(0));
    assert_eq!(stage.until, Until::Quit);
    // The fleet: the training positions, shuffled, with UAV index 3 lowest
    // on battery; one more UAV has quit and one waits (neither gets a slot).
    let st = &stage.starts;
    let fleet = vec![
        member(st[2].x, st[2].y, 1900.0, Status::Serving),
        member(1.0, 1.0, 100.0, Status::Quit),
        member(st[4].x, st[4].y, 1900.0, Status::Serving),
        member(st[1].x + 0.1, st[1].y, 400.0, Status::Serving),
        member(st[3].x, st[3].y, 1800.0, Status::Serving),
        member(5.0, 5.0, 2000.0, Status::Waiting),
        member(st[1].x, st[1].y, 1900.0, Status::Serving),
    ];
    let runner = Runner::new(&s, default_names(fleet.len()));
    let slots = runner.fill(stage, &fleet).unwrap();
    assert_eq!(slots, vec![3, 6, 0, 4, 2]);
}

#[test]
fn the_joiner_slot_takes_the_waiting_uav_and_a_permuted_fleet_gets_the_same_commands() {
    let dir = tempfile::tempdir().unwrap();
    let s = Schedule::load(&write_schedule(
        dir.path(),
        "bringup/scenarios/join-n4.toml",
        &[JOIN],
    ))
    .unwrap();
    assert_eq!(s.stages[0].joiner, Some(4));
    let fleet = vec![
        member(2.0, 2.0, 1500.0, Status::Serving),
        member(5.0, 5.0, 2000.0, Status::Waiting),
        member(8.0, 2.0, 1500.0, Status::Serving),
        member(2.0, 8.0, 1500.0, Status::Serving),
        member(8.0, 8.0, 1500.0, Status::Serving),
    ];
    let mut a = Runner::new(&s, default_names(5));
    assert_eq!(a.fill(&s.stages[0], &fleet).unwrap()[4], 1);
    let moves = a.moves(3, &fleet);
    // The same fleet in another order: every UAV gets the same move.
    let order = [4, 2, 0, 1, 3];
    let permuted: Vec<Member> = order.iter().map(|&i| fleet[i]).collect();
    let mut b = Runner::new(&s, default_names(5));
    let pm = b.moves(3, &permuted);
    for (k, &i) in order.iter().enumerate() {
        assert!(
            (pm[k].direction - moves[i].direction).abs() < 1e-9
                && (pm[k].distance - moves[i].distance).abs() < 1e-9,
            "UAV {i}: {:?} vs {:?}",
            pm[k],
            moves[i]
        );
    }
    // A fleet without a UAV to join cannot fill the joiner slot.
    let no_joiner: Vec<Member> = fleet
        .iter()
        .filter(|m| m.status != Status::Waiting)
        .copied()
        .collect();
    assert!(a.fill(&s.stages[0], &no_joiner).is_err());
}

/// Asserts that `ep`, run on `env`, scores at least passive reaction's SC
/// on the same day.
fn assert_at_least_passive(env: &mut Env, ep: &uavreg::episode::Episode) {
    let p = env.params().clone();
    let score = episode_score(&ep.served, p.beta, p.horizon);
    let pe = run_episode(
        env,
        &mut uavreg::control::passive::Passive::new(Default::default()),
    );
    let passive = episode_score(&pe.served, p.beta, p.horizon);
    assert!(score >= passive, "SC {score} below passive's {passive}");
}

#[test]
fn chain_n5_switches_in_the_epoch_of_each_change_and_beats_passive() {
    let path = root().join("policies/chain-n5.schedule.toml");
    let s = Schedule::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let scenario = Scenario::load(&s.scenario).unwrap();
    let names = default_names(scenario.config.uavs.len());
    s.check(&scenario.config, &names).unwrap();
    let mut c = ScheduleController::new(&s, names);
    let mut env = Env::new(scenario.config.clone());
    let ep = run_episode(&mut env, &mut c);
    let switches: Vec<u32> = c.runner().switches().iter().map(|w| w.epoch).collect();
    // Stage 1 from epoch 0; stage 2 at the first quit, stage 3 at the join:
    // the first decision that sees each change.
    assert_eq!(switches.len(), s.stages.len(), "{switches:?}");
    assert_eq!(switches[0], 0);
    assert_eq!(switches[1..], ep.changes[..2], "{:?}", ep.changes);
    assert_at_least_passive(&mut env, &ep);
}

#[test]
fn a_quit_and_a_join_in_one_epoch_skip_the_join_stage() {
    // Draw 1000044 of chain-n5: the first quitter (UAV 2) quits in the
    // epoch the joiner starts serving. The join stage cannot start (its
    // joiner already serves), so the last stage takes over at once.
    let path = root().join("policies/chain-n5.schedule.toml");
    let s = Schedule::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let day = Scenario::load(&s.scenario)
        .unwrap()
        .drawn(1_000_044)
        .unwrap();
    let names = default_names(day.config.uavs.len());
    let mut c = ScheduleController::new(&s, names);
    let mut env = Env::new(day.config.clone());
    let ep = run_episode(&mut env, &mut c);
    assert_eq!(ep.changes[0], 45, "{:?}", ep.changes);
    let stages: Vec<(u32, usize)> = c
        .runner()
        .switches()
        .iter()
        .map(|w| (w.epoch, w.stage))
        .collect();
    assert_eq!(stages, vec![(0, 0), (45, 2)]);
    assert_at_least_passive(&mut env, &ep);
}

#[test]
fn schedule_file_errors_are_one_line_and_name_the_stage() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let check = |path: &Path| -> String {
        let s = match Schedule::load(path) {
            Err(e) => return e.to_string(),
            Ok(s) => s,
        };
        let scenario = Scenario::load(&s.scenario).unwrap();
        let names = default_names(scenario.config.uavs.len());
        s.check(&scenario.config, &names).unwrap_err().to_string()
    };
    // A stage whose policy does not fit the fleet then: quit-n5 (5 UAVs)
    // on a fleet of 4.
    let e = check(&write_schedule(
        d,
        "bringup/scenarios/quit-n4.toml",
        &[QUIT],
    ));
    assert!(e.contains("stage 1: quit-n5.toml drives 5 UAVs"), "{e}");
    // A join stage with no UAV left to join.
    let e = check(&write_schedule(
        d,
        "bringup/scenarios/chain-n5.toml",
        &[QUIT, JOIN, JOIN],
    ));
    assert!(
        e.contains("stage 3: join-n4.toml drives 5 UAVs (one of them joining)"),
        "{e}"
    );
    // A stage that never ends, followed by another.
    let e = check(&write_schedule(
        d,
        "bringup/scenarios/chain-n5.toml",
        &[
            (
                "policies/quit-n5.toml",
                "bringup/scenarios/quit-n5.toml",
                "end",
            ),
            QUIT,
        ],
    ));
    assert!(e.contains("stage 1 never ends"), "{e}");
    // `until = "join"` for a policy that was not trained on a join.
    let e = check(&write_schedule(
        d,
        "bringup/scenarios/chain-n5.toml",
        &[(
            "policies/quit-n5.toml",
            "bringup/scenarios/quit-n5.toml",
            "join",
        )],
    ));
    assert!(e.contains("stage 1: until = \"join\", but no UAV"), "{e}");
    // A policy paired with a scenario it was not trained on.
    let e = check(&write_schedule(
        d,
        "bringup/scenarios/chain-n5.toml",
        &[(
            "policies/quit-n5.toml",
            "bringup/scenarios/dyn-n5.toml",
            "quit",
        )],
    ));
    assert!(e.contains("stage 1:"), "{e}");
    // An unknown UAV in `slots`.
    let path = write_schedule(d, "bringup/scenarios/chain-n5.toml", &[QUIT]);
    let text = std::fs::read_to_string(&path).unwrap()
        + "slots = [\"uav1\", \"uav2\", \"uav3\", \"uav4\", \"uav9\"]\n";
    std::fs::write(&path, text).unwrap();
    let e = check(&path);
    assert!(e.contains("stage 1: unknown UAV `uav9`"), "{e}");
    // Not a schedule at all.
    std::fs::write(d.join("junk.toml"), "format = 3\n").unwrap();
    let e = check(&d.join("junk.toml"));
    assert!(e.contains("not a schedule file"), "{e}");
    assert!(!e.contains('\n'), "{e}");
}
