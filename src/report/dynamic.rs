//! The page's dynamic-users section: each dynamic scenario's epoch-wise
//! reward and its trajectories over the users.

use std::fmt::Write as _;
use std::path::Path;

use super::plot::{self, Ground, Series};
use super::{ReportError, Row};
use crate::env::Status;
use crate::episode::Episode;
use crate::scenario::Kind;

/// Section 7. Dynamic users: epoch-wise reward and trajectories over the users.
pub(super) fn dynamic_users(w: &mut String, rows: &[Row], fig: &Path) -> Result<(), ReportError> {
    let _ = writeln!(
        w,
        "## Dynamic users: epoch-wise reward and trajectories\n\nTrajectories over epochs 0–50, as the paper shows them: the users at the start (grey dots) and each snapshot's hot-spot centres (crosses, darker later).\n"
    );
    let dynamic: Vec<&Row> = rows
        .iter()
        .filter(|r| r.entry.kind == Kind::Dynamic)
        .collect();
    for r in &dynamic {
        let p = &r.scenario.config.params;
        let nu = r.scenario.config.crowd.len() as f64;
        let reward = |label: &str, ep: &Episode| {
            Series::per_epoch(label, &ep.served, |n| (n as f64 / nu).powf(p.beta))
        };
        let mut series = vec![reward("passive", &r.passive), reward("planner", &r.planner)];
        let best = r.policy.as_ref().map_or(&r.planner, |(_, ep)| ep);
        if let Some((_, ep)) = &r.policy {
            series.push(reward("policy", ep));
        }
        plot::lines(
            &fig.join(format!("reward-{}.svg", r.entry.name)),
            &format!("{}: epoch reward", r.entry.name),
            "epoch",
            "(n/N_u)^2",
            &series,
        )?;
        trajectories(r, best, fig)?;
    }
    for r in &dynamic {
        let _ = writeln!(
            w,
            "![{0} reward](fig/reward-{0}.svg) ![{0} trajectories](fig/traj-{0}.svg)\n",
            r.entry.name
        );
    }
    Ok(())
}

/// The trajectories of `best`'s UAVs over epochs 0–50 of the row's
/// scenario, over its users at the start and its hot-spot centres.
fn trajectories(r: &Row, best: &Episode, fig: &Path) -> Result<(), ReportError> {
    let p = &r.scenario.config.params;
    let k = best.frames.len().min(51);
    let n = best.frames[0].len();
    let uavs: Vec<Vec<(f64, f64)>> = (0..n)
        .map(|i| {
            best.frames[..k]
                .iter()
                .map(|f| (f[i].pos.x, f[i].pos.y))
                .collect()
        })
        .collect();
    let climbing: Vec<usize> = (0..n)
        .map(|i| {
            best.frames[..k]
                .iter()
                .position(|f| f[i].status == Status::Serving)
                .unwrap_or(0)
        })
        .collect();
    let crowd = &r.scenario.config.crowd;
    let mut centres: Vec<Vec<(f64, f64)>> = Vec::new();
    for t in 0..k as u32 {
        let c: Vec<(f64, f64)> = crowd.centres_at(t).iter().map(|c| (c.x, c.y)).collect();
        if centres.last() != Some(&c) {
            centres.push(c);
        }
    }
    let ground = Ground {
        users: crowd.initial().iter().map(|u| (u.x, u.y)).collect(),
        centres,
    };
    plot::trajectories(
        &fig.join(format!("traj-{}.svg", r.entry.name)),
        &format!(
            "{} ({}), epochs 0–50",
            r.entry.name,
            if r.policy.is_some() {
                "policy"
            } else {
                "planner"
            }
        ),
        p.area_side,
        &uavs,
        &climbing,
        &ground,
    )?;
    Ok(())
}
