//! When the next lineup change comes, and who serves after it, as the
//! planner predicts it.

use super::*;

/// The serving set after the next lineup change and the epoch of that change,
/// as predicted at `view` (quits at `costs[i]` unit·s per slot).
pub(super) fn next_change(
    view: &View<'_>,
    costs: &[f64],
    observed: bool,
) -> Option<(u32, Vec<bool>)> {
    let p = &view.config.params;
    let t = view.epoch;
    // Observed, the battery may come as a float32 fraction (ROS's
    // BatteryState): a quit due exactly at a slot boundary must not move by
    // its rounding (about 1e-5 slot at E_cap = 2000).
    let tol = if observed { 1e-3 } else { 1e-9 };
    let climb_slots = |alt: f64| {
        ((p.altitude - alt) / p.climb_per_slot - 1e-9)
            .ceil()
            .max(1.0) as u32
    };
    let when: Vec<Option<u32>> = view
        .uavs
        .iter()
        .zip(costs)
        .map(|(u, &cost)| match u.status {
            Status::Serving => {
                Some(t + ((u.energy - p.e_thre) / cost - tol).ceil().max(1.0) as u32)
            }
            Status::Ascending => Some(t + climb_slots(u.altitude)),
            Status::Waiting if observed => None,
            Status::Waiting => u.launch.map(|l| l + climb_slots(p.h_min)),
            Status::Quit => None,
        })
        .collect();
    let t_next = when.iter().flatten().copied().min()?;
    if t_next > p.horizon {
        return None;
    }
    let after = view
        .uavs
        .iter()
        .zip(&when)
        .map(|(u, w)| match u.status {
            Status::Serving => *w != Some(t_next),
            Status::Ascending | Status::Waiting => *w == Some(t_next),
            Status::Quit => false,
        })
        .collect();
    Some((t_next, after))
}
