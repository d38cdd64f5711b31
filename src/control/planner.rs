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

    /// Before a join: the targets of the set serving now (the handover's
    /// waiting placement, matched to them) and of the set after the join
    /// (the same UAVs to the serving placement, the joiner last), cached
    /// like any other targets.
    fn prepare_handover(
        &mut self,
        view: &View<'_>,
        now: &[bool],
        change: &Option<(u32, Vec<bool>)>,
    ) {
        let Some((tc, after)) = change else { return };
        let joiners: Vec<usize> = (0..after.len()).filter(|&i| after[i] && !now[i]).collect();
        let pre = (now.to_vec(), self.users_key(view, view.epoch));
        let post = (after.clone(), self.users_key(view, *tc));
        if joiners.len() != 1 || self.cache.contains_key(&pre) || self.cache.contains_key(&post) {
            return;
        }
        let p = &view.config.params;
        self.load_users(view, *tc);
        let access = self.access.get_or_insert_with(|| AccessModel::new(p));
        let idx: Vec<usize> = (0..now.len()).filter(|&i| now[i] && after[i]).collect();
        if idx.len() + 1 != after.iter().filter(|a| **a).count() || idx.is_empty() {
            return;
        }
        let h = handover(
            access,
            &self.users,
            idx.len(),
            p.area_side,
            p.d_max,
            &HandoverSearch::default(),
        );
        if h.wait.len() != idx.len() {
            return;
        }
        let here: Vec<Point> = idx.iter().map(|&i| view.uavs[i].pos).collect();
        let slot = assign(&here, &h.wait);
        let wait: Targets = idx
            .iter()
            .zip(&slot)
            .map(|(&i, &k)| (i, h.wait[k]))
            .collect();
        let mut serve: Targets = idx
            .iter()
            .zip(&slot)
            .map(|(&i, &k)| (i, h.serve[k]))
            .collect();
        serve.push((joiners[0], h.serve[idx.len()]));
        serve.sort_by_key(|(i, _)| *i);
        self.cache.insert(pre, wait);
        self.cache.insert(post, serve);
    }

    /// The sweep axis for UAV `i` placed at `targets` over the users of
    /// `users_epoch`: of 7 directions (k·π/8, k = 1..7), the one whose two
    /// sweep ends (±d_max/2) inside the area keep the most users served at the
    /// worse end. The east–west axis (k = 0) is left out: flying east is
    /// α = 0 ≡ 2π, where the actor's α = π(a + 1) needs a saturated tanh
    /// (a = ±1), and an actor imitating an east–west sweep did not learn it
    /// (quit-n6: imitation loss 0.30, the sweeper hovered).
    fn axis_for(
        &mut self,
        view: &View<'_>,
        set: &[bool],
        users_epoch: u32,
        targets: &Targets,
        i: usize,
    ) -> Point {
        let key = ((set.to_vec(), self.users_key(view, users_epoch)), i);
        if let Some(a) = self.axes.get(&key) {
            return *a;
        }
        let p = &view.config.params;
        self.load_users(view, users_epoch);
        let access = self.access.get_or_insert_with(|| AccessModel::new(p));
        let half = p.d_max / 2.0;
        let centre = targets.iter().find(|(j, _)| *j == i).map(|(_, q)| *q);
        let mut best = (i64::MIN, Point::new(1.0, 0.0));
        if let Some(q) = centre {
            let mut eval = crate::model::Evaluator::new();
            for k in 1..8 {
                let ang = std::f64::consts::PI * f64::from(k) / 8.0;
                let u = Point::new(ang.cos(), ang.sin());
                let ends = [
                    Point::new(q.x + half * u.x, q.y + half * u.y),
                    Point::new(q.x - half * u.x, q.y - half * u.y),
                ];
                if !ends.iter().all(|e| e.inside_square(p.area_side)) {
                    continue;
                }
                let worst = ends
                    .iter()
                    .map(|e| {
                        let pos: Vec<Point> = targets
                            .iter()
                            .map(|(j, t)| if *j == i { *e } else { *t })
                            .collect();
                        eval.served(access, &pos, &self.users) as i64
                    })
                    .min()
                    .unwrap_or(0);
                if worst > best.0 {
                    best = (worst, u);
                }
            }
        }
        self.axes.insert(key, best.1);
        best.1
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

/// The serving set after the next lineup change and the epoch of that change,
/// as predicted at `view` (quits at `costs[i]` unit·s per slot).
fn next_change(view: &View<'_>, costs: &[f64], observed: bool) -> Option<(u32, Vec<bool>)> {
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
        self.seen = match &self.forecast {
            Forecast::Off => None,
            Forecast::Motion(m) => Some(m.crowd_seen(view.users, view.epoch)),
            Forecast::CrowdMotion => view
                .config
                .crowd
                .spot_motion()
                .map(|m| m.crowd_seen(view.users, view.epoch)),
        };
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
            view.uavs
                .iter()
                .enumerate()
                .filter(|(_, u)| u.status == Status::Serving)
                .map(|(i, u)| {
                    (
                        i,
                        t + ((u.energy - p.e_thre) / hover).ceil().max(1.0) as u32,
                    )
                })
                .filter(|&(_, q)| q <= p.horizon)
                .min_by_key(|&(_, q)| q)
                .map(|(i, _)| i)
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
        // Which set to place, over which users: the post-change set within
        // `lead` of a lineup change, else the next snapshot within `lead` of a
        // user move, else now.
        let (set, users_epoch) = match (&change, self.schedule(view)) {
            (Some((tc, after)), _) if *tc <= t + self.lead => (after.clone(), *tc),
            (_, None) => (now.clone(), t),
            (_, Some(crowd)) => {
                let soon =
                    (t + 1..=t + self.lead).find(|&e| crowd.snapshot_at(e) != crowd.snapshot_at(t));
                (now.clone(), soon.unwrap_or(t))
            }
        };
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

/// One slot of a sweep across `centre` along `axis` between the ends
/// centre ± d_max/2: from the + half of the sweep (the side of the
/// perpendicular through `centre` that the + end is on) to the − end,
/// otherwise to the + end. The rule only looks at which side `pos` is on, so
/// a UAV a little off the line or past an end (exploration noise, an actor
/// imitating it) still gets a consistent label: fly to the far end.
fn sweep_step(pos: Point, centre: Point, axis: Point, d_max: f64) -> Move {
    let half = d_max / 2.0;
    let along = (pos.x - centre.x) * axis.x + (pos.y - centre.y) * axis.y;
    let plus = Point::new(centre.x + half * axis.x, centre.y + half * axis.y);
    let minus = Point::new(centre.x - half * axis.x, centre.y - half * axis.y);
    if along > 1e-9 {
        fly_toward(pos, minus, d_max)
    } else {
        fly_toward(pos, plus, d_max)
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
