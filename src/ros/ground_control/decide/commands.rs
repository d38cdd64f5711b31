//! An epoch's decision: one command per UAV, from the policy (or the
//! guard), hovering the stale ones and shortening moves at the area's edge.

use super::Decider;
use crate::control::guard::Switch as GuardSwitch;
use crate::control::schedule::{Member, Seen};
use crate::env::{Move, shorten_to_area};
use crate::model::Point;
use crate::ros::msg::{Header, MoveCommand, Time};

/// The decision of one epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The epoch decided.
    pub epoch: u32,
    /// One command per UAV, config order.
    pub commands: Vec<MoveCommand>,
    /// The UAVs commanded to hover because they are stale.
    pub stale: Vec<usize>,
    /// The UAVs whose command was shortened at the area's edge.
    pub shortened: Vec<usize>,
    /// A schedule's stage that starts deciding at this epoch: its number
    /// (1-based), its policy file and the UAV in each of its slots.
    pub switched: Option<(usize, String, Vec<String>)>,
    /// What the schedule warns about at this epoch (a stage that cannot
    /// start).
    pub warnings: Vec<String>,
}

impl Decider {
    /// Decides `epoch` with the newest states held: runs the actor, shortens
    /// moves at the edge, hovers stale UAVs. `None` when `epoch` (or a later
    /// one) was decided already: one command per UAV per epoch.
    pub fn decide(&mut self, epoch: u32) -> Option<Decision> {
        if self.decided.is_some_and(|d| d >= epoch) {
            return None;
        }
        self.decided = Some(epoch);
        let (positions, members) = self.members(epoch);
        let before = self.runner.switches().len();
        // Decoded by the runner, shortened here, so that every move is
        // shortened at the edge (docs/ros.md) whatever the policy's edge rule.
        // The policy's clock starts at the run's first epoch: with wall-clock
        // stamps the epoch itself is about 1.7e8, which no time-aware policy
        // was trained on.
        let origin = self.config.epoch_origin.or(self.start).unwrap_or(0);
        let t = epoch.saturating_sub(origin);
        let d_max = self.runner.policy().meta.action.d_max;
        let (moves, no_users, guard_notes) = self.policy_moves(epoch, t, &members, d_max);
        let switched = self.switched_since(before);
        let mut warnings = self.runner.take_warnings();
        warnings.extend(no_users);
        warnings.extend(guard_notes);
        let mut out = Decision {
            epoch,
            commands: Vec::with_capacity(moves.len()),
            stale: Vec::new(),
            shortened: Vec::new(),
            switched,
            warnings,
        };
        self.command(&mut out, &moves, &positions, d_max);
        Some(out)
    }

    /// Each UAV as the decision sees it at `epoch`: its position (the
    /// area's centre before any pose) and its member record.
    fn members(&self, epoch: u32) -> (Vec<Point>, Vec<Member>) {
        let centre = Point::new(self.config.area_side / 2.0, self.config.area_side / 2.0);
        let positions: Vec<Point> = self
            .held
            .iter()
            .map(|h| h.pose.map_or(centre, |p| p.1))
            .collect();
        let members: Vec<Member> = (0..self.held.len())
            .map(|i| Member {
                pos: positions[i],
                energy: self.held[i].energy.map_or(0.0, |e| e.1),
                altitude: self.held[i].altitude.map_or(0.0, |a| a.1),
                status: self.status(i, epoch),
            })
            .collect();
        (positions, members)
    }

    /// The moves of the policy (or its guard) for `members`, with a note
    /// when the users it needs have not come, and one per guard hand-over.
    fn policy_moves(
        &mut self,
        epoch: u32,
        t: u32,
        members: &[Member],
        d_max: f64,
    ) -> (Vec<Move>, Option<String>, Vec<String>) {
        let mut no_users = None;
        let mut guard_notes = Vec::new();
        let moves = match &self.users {
            None if self.runner.needs_users() => {
                if !self.said_no_users {
                    self.said_no_users = true;
                    no_users = Some(format!(
                        "epoch {epoch}: no users heard on /users; the policy needs them: every UAV hovers until they come"
                    ));
                }
                vec![Move::HOVER; members.len()]
            }
            users => {
                let params = self.config.params(d_max);
                if let Some((_, u)) = users {
                    self.runner.see(u, &params);
                }
                let mine = self.runner.moves(t, members);
                match (self.guard.as_mut(), users) {
                    (Some(g), Some((_, u))) => {
                        let before = g.switches().len();
                        let layout = self.runner.policy().meta.scenario.layout;
                        let seen = Seen::of(members, u, params, layout, "ground_control");
                        // Shortened first, as every controller's moves are
                        // in-process, so that the guard judges what is sent.
                        let side = self.config.area_side;
                        let mine = mine
                            .iter()
                            .zip(members)
                            .map(|(m, u)| shorten_to_area(u.pos, m.sanitized(d_max), side))
                            .collect();
                        let moves = g.choose(&seen.view(t), mine);
                        guard_notes = guard_notes_at(epoch, &g.switches()[before..]);
                        moves
                    }
                    (Some(_), None) => {
                        if !self.said_no_users {
                            self.said_no_users = true;
                            no_users = Some(format!(
                                "epoch {epoch}: no users heard on /users; the guard needs them: the policy runs unguarded until they come"
                            ));
                        }
                        mine
                    }
                    _ => mine,
                }
            }
        };
        (moves, no_users, guard_notes)
    }

    /// The schedule's stage that started among its switches from `before`
    /// on: its number (1-based), its label and the UAV in each slot.
    fn switched_since(&self, before: usize) -> Option<(usize, String, Vec<String>)> {
        self.runner.switches()[before..].last().map(|w| {
            let stage = &self.runner.stages()[w.stage];
            let slots = w
                .slots
                .iter()
                .map(|&i| self.config.uavs[i].clone())
                .collect();
            (w.stage + 1, stage.label(), slots)
        })
    }

    /// `out`'s commands from `moves`: a stale UAV hovers, every other move
    /// is shortened at the area's edge, distances in metres.
    fn command(&self, out: &mut Decision, moves: &[Move], positions: &[Point], d_max: f64) {
        let epoch = out.epoch;
        let c = &self.config;
        let stamp = Time::from_secs(f64::from(epoch) * c.epoch_period);
        for (i, m) in moves.iter().enumerate() {
            let m = if self.held[i].newest_epoch().or(self.start).is_none()
                || self.is_stale(i, epoch)
            {
                out.stale.push(i);
                Move::HOVER
            } else {
                let safe = m.sanitized(d_max);
                let short = shorten_to_area(positions[i], safe, c.area_side);
                if short.distance < safe.distance - 1e-12 {
                    out.shortened.push(i);
                }
                short
            };
            out.commands.push(MoveCommand {
                header: Header::map(stamp),
                epoch,
                direction: m.direction,
                distance: m.distance * c.unit_m,
            });
        }
    }

    /// Decides `epoch` as a hover of every UAV (a deactivated controller):
    /// `None` when `epoch` (or a later one) was decided already.
    pub fn hover(&mut self, epoch: u32) -> Option<Decision> {
        if self.decided.is_some_and(|d| d >= epoch) {
            return None;
        }
        self.decided = Some(epoch);
        let stamp = Time::from_secs(f64::from(epoch) * self.config.epoch_period);
        let commands = (0..self.held.len())
            .map(|_| MoveCommand {
                header: Header::map(stamp),
                epoch,
                direction: Move::HOVER.direction,
                distance: 0.0,
            })
            .collect();
        Some(Decision {
            epoch,
            commands,
            stale: Vec::new(),
            shortened: Vec::new(),
            switched: None,
            warnings: Vec::new(),
        })
    }

    /// The newest epoch decided.
    pub fn decided(&self) -> Option<u32> {
        self.decided
    }
}

/// A line per guard hand-over at `epoch`.
fn guard_notes_at(epoch: u32, switches: &[GuardSwitch]) -> Vec<String> {
    switches
        .iter()
        .map(|w| match w.reason {
            Some(r) => format!(
                "epoch {epoch}: the guard hands the fleet to passive reaction ({r:?}: the policy's moves predict {} served, passive's {})",
                w.predicted.0, w.predicted.1
            ),
            None => format!(
                "epoch {epoch}: the lineup changed; the guard hands the fleet back to the policy"
            ),
        })
        .collect()
}
