//! A proactive planner: the model-based counterpart of the trained policy.
//! It predicts the next lineup change from what the ground station sees (a
//! serving UAV's battery at hover consumption, a launched UAV's climb, the
//! users' schedule) and, `lead` epochs before it, flies the UAVs that will
//! serve after the change to their places in the post-change optimum. A
//! launched UAV flies to its post-join place while it climbs. It supplies the
//! trainer's demonstrations.
//!
//! With `handover`, before a join the serving UAVs wait at the placement of
//! their own optimum from which one slot of flight reaches the best
//! placement with the joiner ([`handover`](super::handover)), instead of
//! any placement of their optimum.
//!
//! `observed` is the planner a ground station can run: it sees only the
//! users now (no schedule of their motion) and a UAV's launch only once it
//! climbs. It is the base of the residual policies
//! ([`trained`](super::trained)); on days whose users stand still it makes
//! the same moves as the planner with one epoch of lead.
//!
//! `forecast` is the observed planner that also knows the family's hot-spot
//! motion ([`SpotMotion`]: the spots' centres and schedule, fixed over the
//! family) and forecasts the users from the users now: on a day whose users
//! move it places for the next snapshot `lead` epochs ahead, as the planner
//! does, without the day's own users.
//!
//! With `sweep`, the next UAV to quit does not hover at its place but sweeps
//! back and forth across it, d_max each slot, along the axis that loses the
//! fewest users: docs/model.md's level flight at v costs 0.72 of the hover power,
//! so a full-length sweep slot costs 7.5 instead of 10 unit·s and the quit
//! comes about a third later (quit-n*: epoch 27 instead of 20).

use std::collections::HashMap;

use super::handover::{HandoverSearch, handover};
use super::matching::assign;
use super::optimum::SearchConfig;
use super::targets::{fly_toward, matched_optimum};
use super::{Controller, View};
use crate::env::{Move, Status};
use crate::model::energy::EnergyModel;
use crate::model::users::{Crowd, SpotMotion};
use crate::model::{AccessModel, Point};

mod change;
mod handover_targets;
mod sweep;

use change::next_change;
use sweep::{next_to_quit, sweep_step};

/// A serving set and a user snapshot.
type PlanKey = (Vec<bool>, usize);
/// Target of each UAV of a set, by UAV index.
type Targets = Vec<(usize, Point)>;

/// Whether the planner forecasts the users, and from which motion.
#[derive(Debug, Clone, PartialEq)]
enum Forecast {
    /// No forecast.
    Off,
    /// From the hot-spot motion of the crowd it runs on.
    CrowdMotion,
    /// From this motion (a policy's sidecar).
    Motion(SpotMotion),
}

/// The planner.
#[derive(Debug, Clone)]
pub struct Planner {
    lead: u32,
    sweep: bool,
    handover: bool,
    observed: bool,
    /// Whether and from what it forecasts the users.
    forecast: Forecast,
    /// The crowd forecast from the users now (forecasting only).
    seen: Option<Crowd>,
    search: SearchConfig,
    /// Sweep axis (unit vector) per (set, snapshot, UAV).
    axes: HashMap<(PlanKey, usize), Point>,
    access: Option<AccessModel>,
    /// Optimum (matched to the UAVs when first computed) per (set, snapshot).
    cache: HashMap<PlanKey, Targets>,
    users: Vec<Point>,
}

impl Planner {
    /// A planner that starts moving `lead` epochs before a change.
    pub fn new(lead: u32, search: SearchConfig) -> Self {
        Self {
            lead,
            sweep: false,
            handover: false,
            observed: false,
            forecast: Forecast::Off,
            seen: None,
            search,
            axes: HashMap::new(),
            access: None,
            cache: HashMap::new(),
            users: Vec::new(),
        }
    }

    /// The same planner, the next UAV to quit sweeping (see the module).
    pub fn sweeping(mut self) -> Self {
        self.sweep = true;
        self
    }

    /// The same planner, seeing only what a ground station sees (see the
    /// module).
    pub fn observed(mut self) -> Self {
        self.observed = true;
        self
    }

    /// The same planner, observed, forecasting the users with `motion`
    /// (`None`: the motion of the crowd it runs on; see the module).
    pub fn forecasting(mut self, motion: Option<SpotMotion>) -> Self {
        self.observed = true;
        self.forecast = motion.map_or(Forecast::CrowdMotion, Forecast::Motion);
        self
    }

    /// The key of the users the planner places for at `epoch`: the crowd's
    /// snapshot, or (observed) a hash of the users seen now, with
    /// (forecasting) the snapshots now and at `epoch`.
    fn users_key(&self, view: &View<'_>, epoch: u32) -> usize {
        if self.observed {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            for u in view.users {
                u.x.to_bits().hash(&mut h);
                u.y.to_bits().hash(&mut h);
            }
            if let Some(c) = &self.seen {
                c.snapshot_at(view.epoch).hash(&mut h);
                c.snapshot_at(epoch).hash(&mut h);
            }
            h.finish() as usize
        } else {
            view.config.crowd.snapshot_at(epoch)
        }
    }

    /// Fills `self.users` with the users placed for at `epoch` (observed:
    /// the users now; forecasting: as forecast for `epoch`).
    fn load_users(&mut self, view: &View<'_>, epoch: u32) {
        if let Some(c) = &self.seen {
            c.positions_at(epoch, &mut self.users);
        } else if self.observed {
            self.users.clear();
            self.users.extend_from_slice(view.users);
        } else {
            view.config.crowd.positions_at(epoch, &mut self.users);
        }
    }

    /// The crowd the planner may read the users' schedule from: the one it
    /// forecasts (forecasting), none (observed) or the day's.
    fn schedule<'a>(&'a self, view: &'a View<'_>) -> Option<&'a Crowd> {
        match (&self.seen, self.observed) {
            (Some(c), _) => Some(c),
            (None, true) => None,
            (None, false) => Some(&view.config.crowd),
        }
    }

    /// The same planner, handing over to a joiner (see the module).
    pub fn handing_over(mut self) -> Self {
        self.handover = true;
        self
    }

    /// The users forecast from the users now, when forecasting.
    fn forecast_users(&self, view: &View<'_>) -> Option<Crowd> {
        match &self.forecast {
            Forecast::Off => None,
            Forecast::Motion(m) => Some(m.crowd_seen(view.users, view.epoch)),
            Forecast::CrowdMotion => view
                .config
                .crowd
                .spot_motion()
                .map(|m| m.crowd_seen(view.users, view.epoch)),
        }
    }

    /// Which set to place, over which users' epoch: the post-change set
    /// within `lead` of a lineup change, else the next snapshot within
    /// `lead` of a user move, else now.
    fn placement(
        &self,
        view: &View<'_>,
        now: &[bool],
        change: &Option<(u32, Vec<bool>)>,
    ) -> (Vec<bool>, u32) {
        let t = view.epoch;
        match (change, self.schedule(view)) {
            (Some((tc, after)), _) if *tc <= t + self.lead => (after.clone(), *tc),
            (_, None) => (now.to_vec(), t),
            (_, Some(crowd)) => {
                let soon =
                    (t + 1..=t + self.lead).find(|&e| crowd.snapshot_at(e) != crowd.snapshot_at(t));
                (now.to_vec(), soon.unwrap_or(t))
            }
        }
    }

    /// Targets for the UAVs of `set` over the users of `users_epoch`,
    /// computed once per (set, snapshot) from the UAVs' positions then.
    fn targets_for(&mut self, view: &View<'_>, set: &[bool], users_epoch: u32) -> Targets {
        let p = &view.config.params;
        let key = (set.to_vec(), self.users_key(view, users_epoch));
        if let Some(t) = self.cache.get(&key) {
            return t.clone();
        }
        self.load_users(view, users_epoch);
        let access = self.access.get_or_insert_with(|| AccessModel::new(p));
        let idx: Vec<usize> = (0..set.len()).filter(|&i| set[i]).collect();
        let here: Vec<Point> = idx.iter().map(|&i| view.uavs[i].pos).collect();
        let targets: Targets = idx
            .into_iter()
            .zip(matched_optimum(
                access,
                &self.users,
                &here,
                p.area_side,
                &self.search,
            ))
            .collect();
        self.cache.insert(key, targets.clone());
        targets
    }
}

impl Controller for Planner {
    fn name(&self) -> String {
        if self.forecast != Forecast::Off {
            format!("planner(lead {}, forecast)", self.lead)
        } else if self.observed {
            format!("planner(lead {}, observed)", self.lead)
        } else if self.handover {
            format!("planner(lead {}, handover)", self.lead)
        } else {
            format!("planner(lead {})", self.lead)
        }
    }

    fn reset(&mut self) {
        self.cache.clear();
        self.axes.clear();
    }

    fn act(&mut self, view: &View<'_>) -> Vec<Move> {
        let p = &view.config.params;
        self.seen = self.forecast_users(view);
        let energy = EnergyModel::new(p);
        let hover = energy.slot(0.0);
        let now: Vec<bool> = view
            .uavs
            .iter()
            .map(|u| u.status == Status::Serving)
            .collect();
        let t = view.epoch;
        // The next UAV to quit (within the horizon, at hover consumption)
        // sweeps, when sweeping; its quit then comes at the sweep's cost.
        let sweeper = if self.sweep {
            next_to_quit(view, hover)
        } else {
            None
        };
        let costs: Vec<f64> = (0..view.uavs.len())
            .map(|i| {
                if Some(i) == sweeper {
                    energy.slot(p.d_max)
                } else {
                    hover
                }
            })
            .collect();
        let change = next_change(view, &costs, self.observed);
        if self.handover {
            self.prepare_handover(view, &now, &change);
        }
        let (set, users_epoch) = self.placement(view, &now, &change);
        let targets = self.targets_for(view, &set, users_epoch);
        // The sweeper sweeps around its place in the current set until it
        // quits, even while the others already head for theirs after it.
        let sweep_move = sweeper.map(|i| {
            let mine = self.targets_for(view, &now, t);
            let axis = self.axis_for(view, &now, t, &mine, i);
            let q = mine.iter().find(|(j, _)| *j == i).map(|(_, q)| *q);
            q.map_or(Move::HOVER, |q| {
                sweep_step(view.uavs[i].pos, q, axis, p.d_max)
            })
        });
        // A climbing UAV heads for its place after it joins, whatever else.
        let climbing = view.uavs.iter().any(|u| u.status == Status::Ascending);
        let join_targets = match change {
            Some((tc, after)) if climbing => self.targets_for(view, &after, tc),
            _ => Vec::new(),
        };
        view.uavs
            .iter()
            .enumerate()
            .map(|(i, u)| {
                if Some(i) == sweeper
                    && let Some(m) = sweep_move
                {
                    return m;
                }
                let target = match u.status {
                    Status::Serving => targets.iter().find(|(j, _)| *j == i).map(|(_, q)| *q),
                    Status::Ascending => {
                        join_targets.iter().find(|(j, _)| *j == i).map(|(_, q)| *q)
                    }
                    _ => None,
                };
                target.map_or(Move::HOVER, |q| fly_toward(u.pos, q, p.d_max))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_labels_are_consistent_off_the_line() {
        let c = Point::new(5.0, 5.0);
        let axis = Point::new(1.0, 0.0);
        // On the line: centre → + end (half a slot), ends → the other end.
        let m = sweep_step(c, c, axis, 1.0);
        assert!((m.distance - 0.5).abs() < 1e-12 && m.direction.abs() < 1e-12);
        let m = sweep_step(Point::new(5.5, 5.0), c, axis, 1.0);
        assert!((m.distance - 1.0).abs() < 1e-12);
        assert!((m.direction - std::f64::consts::PI).abs() < 1e-12);
        // Slightly off the line near the + end: still heads for the − end.
        let m = sweep_step(Point::new(5.45, 5.03), c, axis, 1.0);
        assert!((m.direction - std::f64::consts::PI).abs() < 0.1, "{m:?}");
        // Past the − end: heads back for the + end.
        let m = sweep_step(Point::new(4.3, 4.98), c, axis, 1.0);
        assert!(m.direction.cos() > 0.99, "{m:?}");
    }
}
