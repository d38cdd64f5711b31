//! The page's section on runs with several lineup changes: each scenario of
//! [`CHAINS`] under its policy schedule, beside passive reaction and the
//! planners, with the stage switches marked.

use std::fmt::Write as _;
use std::path::Path;

use super::plot::{self, Series};
use super::{Inputs, ReportError};
use crate::control::optimum::SearchConfig;
use crate::control::passive::Passive;
use crate::control::planner::Planner;
use crate::control::schedule::{ScheduleController, Switch};
use crate::env::{Env, default_names};
use crate::episode::{Episode, run_episode};
use crate::measure::episode_score;
use crate::policy::{Artifacts, Schedule};
use crate::scenario::{CHAINS, Scenario};

/// The section: one table row, one stage table and one figure per chain.
pub(super) fn section(w: &mut String, inputs: &Inputs, fig: &Path) -> Result<(), ReportError> {
    let _ = writeln!(
        w,
        "## Several lineup changes: policy schedules\n\nAs the paper does it (\"a different trained agent for each lineup change … sequentially\"): a schedule runs one policy per change and moves to the next once the change its stage was trained for has happened. The slots of each stage's policy are filled when it starts: the joiner slot by the UAV that climbs or waits to launch, the quitter slot by the serving UAV with the least battery, the others by least total distance to where the policy's UAVs started in training. A stage whose situation no shipped policy was trained for has its own scenario (`bringup/scenarios/stages/`), starting where the stage before it leaves the fleet.\n\n| scenario | passive | planner | sweeping planner | schedule | schedule / passive | schedule / best planner | target | stage switches |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mut details = String::new();
    for entry in &CHAINS {
        let scenario = Scenario::load(&inputs.scenarios.join(format!("{}.toml", entry.name)))?;
        let path = Artifacts::new(&inputs.policies, entry.name).schedule();
        let schedule = Schedule::load(&path)?;
        let names = default_names(scenario.config.uavs.len());
        schedule.check(&scenario.config, &names)?;
        let mut env = Env::new(scenario.config.clone());
        let search = SearchConfig::default();
        let passive = run_episode(&mut env, &mut Passive::new(search));
        let planner = run_episode(&mut env, &mut Planner::new(1, search));
        let sweeper = run_episode(&mut env, &mut Planner::new(1, search).sweeping());
        let mut ctrl = ScheduleController::new(&schedule, names.clone());
        let ran = run_episode(&mut env, &mut ctrl);
        let p = &scenario.config.params;
        let sc = |ep: &Episode| episode_score(&ep.served, p.beta, p.horizon);
        let best = sc(&planner).max(sc(&sweeper));
        let ok = sc(&ran) >= sc(&passive) && sc(&ran) >= 0.99 * best;
        let switches = ctrl.runner().switches();
        let epochs: Vec<String> = switches[1..].iter().map(|s| s.epoch.to_string()).collect();
        let _ = writeln!(
            w,
            "| {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.2}% | {:.2}% | {} | {} |",
            entry.name,
            sc(&passive),
            sc(&planner),
            sc(&sweeper),
            sc(&ran),
            100.0 * sc(&ran) / sc(&passive),
            100.0 * sc(&ran) / best,
            if ok { "met" } else { "**missed**" },
            epochs.join(", ")
        );
        let _ = writeln!(
            details,
            "\n### {}\n\n{}. Lineup changes under the schedule at epochs {}.\n\n| stage | policy | trained on | decides from epoch | slots | on its own scenario: SC / passive | wall time | command |\n|---|---|---|---|---|---|---|---|",
            entry.name,
            scenario.file.description,
            ran.changes
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        );
        stage_rows(&mut details, &schedule, switches, &names);
        let served = |label: &str, ep: &Episode| Series::per_epoch(label, &ep.served, |n| n as f64);
        let file = format!("served-{}.svg", entry.name);
        let marks: Vec<f64> = switches[1..].iter().map(|s| f64::from(s.epoch)).collect();
        plot::lines_marked(
            &fig.join(&file),
            &format!("{}: served users (grey: stage switches)", entry.name),
            "epoch",
            "served users",
            &[
                served("passive", &passive),
                served("planner", &planner),
                served("schedule", &ran),
            ],
            &marks,
        )?;
        let _ = writeln!(details, "\n![{} served per epoch](fig/{file})", entry.name);
    }
    w.push_str(&details);
    w.push('\n');
    Ok(())
}

/// One row per stage the schedule ran: its policy, what it was trained on,
/// when it started deciding and on which UAVs, and how it was made.
fn stage_rows(details: &mut String, schedule: &Schedule, switches: &[Switch], names: &[String]) {
    for s in switches {
        let stage = &schedule.stages[s.stage];
        let slots: Vec<&str> = s.slots.iter().map(|&i| names[i].as_str()).collect();
        let meta = &stage.policy.meta;
        let _ = writeln!(
            details,
            "| {} | `{}` | `{}` | {} | {} | {:.0} / {:.0} | {:.0} s | `{}` |",
            s.stage + 1,
            stage.label(),
            stage
                .trained_on
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            s.epoch,
            slots.join(", "),
            meta.evaluation.score,
            meta.evaluation.passive_score,
            meta.training.wall_time_s,
            meta.training.command
        );
    }
}
