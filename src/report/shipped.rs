//! The page's last section: the shipped policies and how each was made.

use std::fmt::Write as _;

use super::{Inputs, Row, read_csv};
use crate::policy::Artifacts;

/// Section 8. The shipped policies and how each was made.
pub(super) fn shipped(w: &mut String, rows: &[Row], inputs: &Inputs) {
    let _ = writeln!(
        w,
        "## How the shipped policies were made\n\nEach shipped policy is a *residual policy* (docs/model.md, \"Residual policies\"): its base is the observed planner (planner:1 seeing only what a ground station sees: the UAVs and the users now; on the dyn-* families `planner:1:forecast`, which also knows the family's hot-spot motion and forecasts the users from the users now), and its actor, which reads the scenario's state and a view of the users (the base's moves and the users in each UAV's disk), adds a correction of at most 0.2·d_max to each move. The actor starts at zero (the policy is its base) and its weights are searched by `uavreg tune` on the mean ratio to the base over 16 *training* days of the family (seeds 1..16; the held-out days start at seed 1,000,000), the same days for every candidate, the incumbent kept unless beaten, and the result kept only if it also beats the base by at least 0.1% on 32 validation days (seeds 17..48) with no validation day worse. *training-day gain* is what the search added on the training days; no shipped policy kept it, so each is its base. Before the search, every command runs the paper's learner as an *RL stage* (`tune --rl-episodes 200`): TD3 in the APC host/worker structure over the same training days, warm-started from the clone (the zero actor, which is the base), the reward less the base's. *RL stage* gives its episodes and its best greedy test, the tested actor's mean ratio to the base over the training days (its log is `policies/NAME.log.csv`); the search starts from the stage's trained actor only where that beats the start there. Every family's best test is below 1: the stage's actor loses to its own warm start on the training days (and on held-out days, in the held-out ablation above), so the search starts from the base, and no shipped policy keeps the stage's actor either. On the dyn-* families, whose stage is slower, the commands lift the stage's wall budget (`--rl-set max_minutes=60`) so that it runs its 200 episodes on any machine. *wall time* is the whole `tune` command's on the 2-core machine (the days' bases, the RL stage, the search, the validation and the evaluation), beside another run except dyn-quit-n5's, alone (docs/training.md gives each one's CPU time); rerun, every command gave its policy's weights again.\n\n| policy | stages | hidden | RL stage | search episodes | training-day gain | wall time | SC (file) | passive SC (file) | command |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        if let Some((p, ep)) = &r.policy {
            let t = &p.meta.training;
            let files = Artifacts::new(&inputs.policies, &p.meta.name);
            let log = files.search_log();
            let gain = read_csv(&log).and_then(|rows| {
                let last: f64 = rows.last()?.get(3)?.parse().ok()?;
                Some(format!("{:+.4}%", 100.0 * (last - 1.0)))
            });
            let _ = writeln!(
                w,
                "| {} | {} | {:?} | {} | {} | {} | {:.0} s | {:.0} | {:.0} | `{}` |",
                p.meta.name,
                t.algorithm,
                p.meta.actor.hidden,
                rl_stage(&files.training_log()),
                t.search_episodes,
                gain.unwrap_or_else(|| "–".into()),
                t.wall_time_s,
                r.sc(ep),
                r.sc(&r.passive),
                t.command
            );
        }
    }
}

/// The RL stage's cell: its episodes and its best greedy test (the tested
/// actor's mean ratio to the base over the training days), from the stage's
/// episode log; `–` without one.
fn rl_stage(log: &std::path::Path) -> String {
    let Some(rows) = read_csv(log) else {
        return "–".into();
    };
    let best = rows
        .iter()
        .filter_map(|r| r.get(9)?.parse::<f64>().ok())
        .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))));
    match best {
        Some(b) => format!("{} episodes, best test {b:.4}", rows.len()),
        None => format!("{} episodes, no test", rows.len()),
    }
}
