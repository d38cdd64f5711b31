//! What a stage's residual policy sees of UAVs known only by their
//! readings: [`Seen`], and the moves it gives there.

use super::*;

impl Runner {
    /// Stage `k`'s residual policy on the UAVs in `slots`, over the users
    /// seen ([`Runner::see`]).
    pub(super) fn residual_moves(
        &mut self,
        k: usize,
        epoch: u32,
        slots: &[usize],
        members: &[Member],
    ) -> Vec<Move> {
        let meta = &self.stages[k].policy.meta.scenario;
        let picked: Vec<Member> = slots.iter().map(|&i| members[i]).collect();
        let seen = Seen::of(
            &picked,
            &self.users,
            self.params.clone(),
            meta.layout,
            &meta.name,
        );
        match self.residual[k].as_mut() {
            Some(c) => c.act(&seen.view(epoch)),
            None => vec![Move::HOVER; slots.len()],
        }
    }
}

/// What a controller sees of UAVs known only by their readings (ground
/// control): the UAVs, the users and a configuration made of the model's
/// constants, from which a [`View`] is lent. The configuration's crowd is
/// the users seen now; a controller that reads the future of the users
/// (the planner without `observed`) must not be run on it.
#[derive(Debug, Clone)]
pub struct Seen {
    uavs: Vec<Uav>,
    users: Vec<Point>,
    config: EnvConfig,
}

impl Seen {
    /// `members` (in the controller's order) and `users` under `params`,
    /// the state in `layout`; `name` names the configuration.
    pub fn of(
        members: &[Member],
        users: &[Point],
        params: Params,
        layout: crate::env::StateLayout,
        name: &str,
    ) -> Self {
        let uavs: Vec<Uav> = members
            .iter()
            .map(|m| Uav {
                pos: m.pos,
                energy: m.energy,
                altitude: m.altitude,
                status: m.status,
                launch: None,
                climbed: 0,
            })
            .collect();
        let config = EnvConfig {
            name: name.to_string(),
            params,
            crowd: Crowd::fixed(users.to_vec()),
            uavs: uavs
                .iter()
                .map(|u| UavInit {
                    pos: u.pos,
                    energy: u.energy,
                    launch: None,
                })
                .collect(),
            layout,
        };
        Self {
            uavs,
            users: users.to_vec(),
            config,
        }
    }

    /// The view at `epoch`.
    pub fn view(&self, epoch: u32) -> View<'_> {
        View {
            epoch,
            uavs: &self.uavs,
            users: &self.users,
            config: &self.config,
        }
    }
}
