//! The runtime guard (the Simplex pattern of runtime assurance): a policy
//! runs while its commands do not predict markedly fewer served users than
//! passive reaction's; otherwise passive reaction takes over.
//!
//! Each epoch both the policy and passive reaction propose moves. The guard
//! predicts the next epoch's served count for each from the users seen now
//! and the UAVs serving now, moved as proposed. When the policy's prediction
//! is lower than passive's by more than `margin` users for `epochs` epochs
//! in a row, or a policy move would leave the area, passive reaction takes
//! over. It hands back at the next lineup change: a policy is trained to
//! act *before* a change, and between changes passive reaction holds the
//! static optimum, which a policy cannot beat there.

use serde::Serialize;

use super::passive::Passive;
use super::{Controller, View};
use crate::env::{EDGE_TOLERANCE, Move, Status};
use crate::model::{AccessModel, Evaluator, Point};

/// The guard's knobs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardConfig {
    /// Users by which the policy's prediction may fall short of passive's.
    pub margin: f64,
    /// Epochs in a row of falling short before passive takes over (≥ 1).
    pub epochs: u32,
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self {
            margin: 2.0,
            epochs: 2,
        }
    }
}

/// Why passive reaction took over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// The policy's predicted served count fell short for `epochs` epochs.
    FewerServed,
    /// A policy move would have left the area.
    LeavesArea,
}

/// One change of who is in charge.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Switch {
    /// The epoch whose moves the new controller chose.
    pub epoch: u32,
    /// Whether passive took over (`true`) or handed back (`false`).
    pub to_passive: bool,
    /// Why passive took over (handing back: `None`).
    pub reason: Option<Reason>,
    /// The two predictions at the switch (policy, passive).
    pub predicted: (usize, usize),
}

/// The guard's state over an episode: passive reaction beside the policy,
/// who is in charge, the switches. [`Guarded`] wraps a [`Controller`] with
/// it; ground_control runs it on its own decisions.
#[derive(Debug, Clone)]
pub struct GuardCore {
    passive: Passive,
    config: GuardConfig,
    access: Option<AccessModel>,
    eval: Evaluator,
    short: u32,
    in_charge_passive: bool,
    serving: Vec<bool>,
    switches: Vec<Switch>,
}

impl GuardCore {
    /// A guard with `config`, passive reaction as the fallback.
    pub fn new(config: GuardConfig) -> Self {
        Self {
            passive: Passive::default(),
            config,
            access: None,
            eval: Evaluator::new(),
            short: 0,
            in_charge_passive: false,
            serving: Vec::new(),
            switches: Vec::new(),
        }
    }

    /// The switches since the last reset, in order.
    pub fn switches(&self) -> &[Switch] {
        &self.switches
    }

    /// Whether passive reaction is in charge now.
    pub fn passive_in_charge(&self) -> bool {
        self.in_charge_passive
    }

    /// Forgets the episode.
    pub fn reset(&mut self) {
        self.passive.reset();
        self.short = 0;
        self.in_charge_passive = false;
        self.serving.clear();
        self.switches.clear();
    }

    /// The served count predicted for `moves` at `view`: the UAVs serving
    /// now, moved, over the users now.
    fn predict(&mut self, view: &View<'_>, moves: &[Move]) -> usize {
        let access = self
            .access
            .get_or_insert_with(|| AccessModel::new(&view.config.params));
        let at: Vec<Point> = view
            .uavs
            .iter()
            .zip(moves)
            .filter(|(u, _)| u.status == Status::Serving)
            .map(|(u, m)| u.pos.moved(m.direction, m.distance))
            .collect();
        self.eval.served(access, &at, view.users)
    }

    /// The moves to send at `view` given the policy's `mine`: the policy's,
    /// or passive reaction's once it has taken over (see the module).
    /// Passive reaction runs every epoch, so that it is ready to take over.
    pub fn choose(&mut self, view: &View<'_>, mine: Vec<Move>) -> Vec<Move> {
        let theirs = self.passive.act(view);
        let serving: Vec<bool> = view
            .uavs
            .iter()
            .map(|u| u.status == Status::Serving)
            .collect();
        let changed = !self.serving.is_empty() && serving != self.serving;
        self.serving = serving;
        let p_mine = self.predict(view, &mine);
        let p_theirs = self.predict(view, &theirs);
        if self.in_charge_passive {
            if changed {
                self.in_charge_passive = false;
                self.short = 0;
                self.switches.push(Switch {
                    epoch: view.epoch,
                    to_passive: false,
                    reason: None,
                    predicted: (p_mine, p_theirs),
                });
                return mine;
            }
            return theirs;
        }
        let side = view.config.params.area_side;
        let leaves = view.uavs.iter().zip(&mine).any(|(u, m)| {
            let q = u.pos.moved(m.direction, m.distance);
            q.x < -EDGE_TOLERANCE
                || q.y < -EDGE_TOLERANCE
                || q.x > side + EDGE_TOLERANCE
                || q.y > side + EDGE_TOLERANCE
        });
        if (p_mine as f64) < p_theirs as f64 - self.config.margin {
            self.short += 1;
        } else {
            self.short = 0;
        }
        let reason = if leaves {
            Some(Reason::LeavesArea)
        } else if self.short >= self.config.epochs.max(1) {
            Some(Reason::FewerServed)
        } else {
            None
        };
        match reason {
            Some(r) => {
                self.in_charge_passive = true;
                self.switches.push(Switch {
                    epoch: view.epoch,
                    to_passive: true,
                    reason: Some(r),
                    predicted: (p_mine, p_theirs),
                });
                theirs
            }
            None => mine,
        }
    }
}

/// A policy under the guard.
pub struct Guarded<C> {
    policy: C,
    core: GuardCore,
}

impl<C: Controller> Guarded<C> {
    /// `policy` under the guard `config`, with passive reaction as fallback.
    pub fn new(policy: C, config: GuardConfig) -> Self {
        Self {
            policy,
            core: GuardCore::new(config),
        }
    }

    /// The switches of this episode, in order.
    pub fn switches(&self) -> &[Switch] {
        self.core.switches()
    }
}

impl<C: Controller> Controller for Guarded<C> {
    fn name(&self) -> String {
        format!("{} (guarded)", self.policy.name())
    }

    fn guard_switches(&self) -> &[Switch] {
        self.core.switches()
    }

    fn reset(&mut self) {
        self.policy.reset();
        self.core.reset();
    }

    fn act(&mut self, view: &View<'_>) -> Vec<Move> {
        let mine = self.policy.act(view);
        self.core.choose(view, mine)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Env;
    use crate::episode::run_episode;

    /// A policy that flies every UAV west at d_max: it loses the users.
    struct West;
    impl Controller for West {
        fn name(&self) -> String {
            "west".into()
        }
        fn act(&mut self, view: &View<'_>) -> Vec<Move> {
            vec![
                Move {
                    direction: std::f64::consts::PI,
                    distance: view.config.params.d_max,
                };
                view.uavs.len()
            ]
        }
    }

    fn quit_n5() -> std::sync::Arc<crate::env::EnvConfig> {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/bringup/scenarios/quit-n5.toml"
        );
        crate::scenario::Scenario::load(std::path::Path::new(path))
            .unwrap()
            .config
    }

    #[test]
    fn passive_takes_over_from_a_bad_policy_and_hands_back_at_the_change() {
        let config = quit_n5();
        let mut env = Env::new(config);
        let mut g = Guarded::new(West, GuardConfig::default());
        let ep = run_episode(&mut env, &mut g);
        let sw = g.switches();
        assert!(sw[0].to_passive, "{sw:?}");
        assert!(sw[0].epoch <= 2, "{sw:?}");
        // Handed back at the quit, taken over again soon after.
        assert!(sw.iter().any(|s| !s.to_passive), "{sw:?}");
        let mut passive = Passive::default();
        let pe = run_episode(&mut env, &mut passive);
        let p = &env.config().params;
        let sc = |s: &[usize]| crate::measure::episode_score(s, p.beta, p.horizon);
        assert!(
            sc(&ep.served) > 0.9 * sc(&pe.served),
            "{} vs {}",
            sc(&ep.served),
            sc(&pe.served)
        );
        assert!(ep.terminated_at.is_none());
    }

    #[test]
    fn a_good_policy_is_left_alone() {
        let mut env = Env::new(quit_n5());
        let mut g = Guarded::new(Passive::default(), GuardConfig::default());
        run_episode(&mut env, &mut g);
        assert!(g.switches().is_empty(), "{:?}", g.switches());
    }
}
