//! A proactive planner: the model-based counterpart of the trained policy.
//! It predicts the next lineup change from what the ground station sees (a
//! serving UAV's battery at hover consumption, a launched UAV's climb, the
//! users' schedule) and, `lead` epochs before it, flies the UAVs that will
//! serve after the change to their places in the post-change optimum. A
//! launched UAV flies to its post-join place while it climbs. It supplies the
//! trainer's demonstrations.

use std::collections::HashMap;

use super::optimum::SearchConfig;
use super::targets::{fly_toward, matched_optimum};
use super::{Controller, View};
use crate::env::{Move, Status};
use crate::model::energy::EnergyModel;
use crate::model::{AccessModel, Point};

/// A serving set and a user snapshot.
type PlanKey = (Vec<bool>, usize);
/// Target of each UAV of a set, by UAV index.
type Targets = Vec<(usize, Point)>;

/// The planner.
#[derive(Debug, Clone)]
pub struct Planner {
    lead: u32,
    search: SearchConfig,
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
            search,
            access: None,
            cache: HashMap::new(),
            users: Vec::new(),
        }
    }

    /// Epochs it moves ahead of a change.
    pub fn lead(&self) -> u32 {
        self.lead
    }

    /// Targets for the UAVs of `set` over the users of `users_epoch`,
    /// computed once per (set, snapshot) from the UAVs' positions then.
    fn targets_for(&mut self, view: &View<'_>, set: &[bool], users_epoch: u32) -> Targets {
        let p = &view.config.params;
        let crowd = &view.config.crowd;
        let key = (set.to_vec(), crowd.snapshot_at(users_epoch));
        if let Some(t) = self.cache.get(&key) {
            return t.clone();
        }
        let access = self.access.get_or_insert_with(|| AccessModel::new(p));
        crowd.positions_at(users_epoch, &mut self.users);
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
/// as predicted at `view` (quits at hover consumption).
fn next_change(view: &View<'_>, hover_cost: f64) -> Option<(u32, Vec<bool>)> {
    let p = &view.config.params;
    let t = view.epoch;
    let climb_slots = |alt: f64| {
        ((p.altitude - alt) / p.climb_per_slot - 1e-9)
            .ceil()
            .max(1.0) as u32
    };
    let when: Vec<Option<u32>> = view
        .uavs
        .iter()
        .map(|u| match u.status {
            Status::Serving => {
                Some(t + ((u.energy - p.e_thre) / hover_cost - 1e-9).ceil().max(1.0) as u32)
            }
            Status::Ascending => Some(t + climb_slots(u.altitude)),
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
        format!("planner(lead {})", self.lead)
    }

    fn reset(&mut self) {
        self.cache.clear();
    }

    fn act(&mut self, view: &View<'_>) -> Vec<Move> {
        let p = &view.config.params;
        let crowd = &view.config.crowd;
        let hover = EnergyModel::new(p).slot(0.0);
        let now: Vec<bool> = view
            .uavs
            .iter()
            .map(|u| u.status == Status::Serving)
            .collect();
        let t = view.epoch;
        // Which set to place, over which users: the post-change set within
        // `lead` of a lineup change, else the next snapshot within `lead` of a
        // user move, else now.
        let (set, users_epoch) = match next_change(view, hover) {
            Some((tc, after)) if tc <= t + self.lead => (after, tc),
            _ => {
                let soon =
                    (t + 1..=t + self.lead).find(|&e| crowd.snapshot_at(e) != crowd.snapshot_at(t));
                (now.clone(), soon.unwrap_or(t))
            }
        };
        let targets = self.targets_for(view, &set, users_epoch);
        // A climbing UAV heads for its place after it joins, whatever else.
        let climbing = view.uavs.iter().any(|u| u.status == Status::Ascending);
        let join_targets = match next_change(view, hover) {
            Some((tc, after)) if climbing => self.targets_for(view, &after, tc),
            _ => Vec::new(),
        };
        view.uavs
            .iter()
            .enumerate()
            .map(|(i, u)| {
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
