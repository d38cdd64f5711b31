//! The page's last section: the shipped policies and how each was made.

use std::fmt::Write as _;

use super::{Inputs, Row, read_csv};
use crate::policy::Artifacts;

/// Section 8. The shipped policies and how each was made.
pub(super) fn shipped(w: &mut String, rows: &[Row], inputs: &Inputs) {
    let _ = writeln!(
        w,
        "## How the shipped policies were made\n\nEach shipped policy is a *residual policy* (docs/model.md, \"Residual policies\"): its base is the observed planner (planner:1 seeing only what a ground station sees: the UAVs and the users now; on the dyn-* families `planner:1:forecast`, which also knows the family's hot-spot motion and forecasts the users from the users now), and its actor, which reads the scenario's state and a view of the users (the base's moves and the users in each UAV's disk), adds a correction of at most 0.2·d_max to each move. The actor starts at zero (the policy is its base) and its weights are searched by `uavreg tune` on the mean ratio to the base over 16 *training* days of the family (seeds 1..16; the held-out days start at seed 1,000,000), the same days for every candidate, the incumbent kept unless beaten, and the result kept only if it also beats the base by at least 0.1% on 32 validation days (seeds 17..48) with no validation day worse. *training-day gain* is what the search added on the training days; no shipped policy kept it, so each is its base. No shipped policy was trained by DDPG or TD3: the paper's learner can run as a stage of this recipe (`tune --rl-episodes`, TD3 in the APC structure over the same training days, from the zero actor), and the held-out ablation above shows what it does there. *wall time* is the whole `tune` command's on the 2-core machine (the days' bases, the search, the validation and the evaluation); rerun, every command gave its policy's weights again.\n\n| policy | stages | hidden | search episodes | training-day gain | wall time | SC (file) | passive SC (file) | command |\n|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        if let Some((p, ep)) = &r.policy {
            let t = &p.meta.training;
            let log = Artifacts::new(&inputs.policies, &p.meta.name).search_log();
            let gain = read_csv(&log).and_then(|rows| {
                let last: f64 = rows.last()?.get(3)?.parse().ok()?;
                Some(format!("{:+.4}%", 100.0 * (last - 1.0)))
            });
            let _ = writeln!(
                w,
                "| {} | {} | {:?} | {} | {} | {:.0} s | {:.0} | {:.0} | `{}` |",
                p.meta.name,
                t.algorithm,
                p.meta.actor.hidden,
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
