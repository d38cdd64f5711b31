//! Controllers: turn what the ground station sees into one move per UAV.
//!
//! - [`hold`]: every UAV hovers where it is.
//! - [`passive`]: the paper's passive reaction, which flies to the static
//!   optimum only after the lineup or the users change.
//! - [`optimum`]: the seeded global search for the static optimum.
//! - [`matching`]: least-total-distance assignment of targets to UAVs.
//! - [`planner`]: a proactive planner that moves before a known change.
//! - [`handover`]: the placement pair a planner hands over to a joiner with.
//! - [`trained`]: a trained actor (and a residual policy on the observed
//!   planner).
//! - [`guard`]: the runtime guard, passive reaction taking over a policy.
//! - [`schedule`]: a policy schedule, one trained actor per lineup change.
//! - [`targets`]: matched optimum targets and straight flight, shared.

pub mod guard;
pub mod handover;
pub mod hold;
pub mod matching;
pub mod optimum;
pub mod passive;
pub mod planner;
pub mod schedule;
pub mod targets;
pub mod trained;

use crate::env::{Env, EnvConfig, Move, Uav};
use crate::model::Point;

/// What a controller sees at an epoch.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    /// The epoch t.
    pub epoch: u32,
    /// Every UAV of the scenario, UAV 1 first.
    pub uavs: &'a [Uav],
    /// The users at epoch t (a planner uses them; a trained policy does not).
    pub users: &'a [Point],
    /// The scenario's configuration.
    pub config: &'a EnvConfig,
}

impl<'a> View<'a> {
    /// The view of `env` at its current epoch.
    pub fn of(env: &'a Env) -> Self {
        Self {
            epoch: env.epoch(),
            uavs: env.uavs(),
            users: env.users(),
            config: env.config(),
        }
    }

    /// The raw state vector S_t in the scenario's layout.
    pub fn observation(&self) -> Vec<f64> {
        let mut v = Vec::new();
        self.config.layout.encode(self.uavs, self.epoch, &mut v);
        v
    }
}

/// A controller: one move per UAV and epoch.
pub trait Controller {
    /// A short name for reports (`hold`, `passive`, `policy:…`).
    fn name(&self) -> String;

    /// Forgets everything from a previous episode.
    fn reset(&mut self) {}

    /// The moves for epoch `view.epoch`, one per UAV of the scenario.
    fn act(&mut self, view: &View<'_>) -> Vec<Move>;

    /// A guarded controller's switches between the policy and passive
    /// reaction this episode ([`guard::Guarded`]); none for the others.
    fn guard_switches(&self) -> &[guard::Switch] {
        &[]
    }
}

impl<C: Controller + ?Sized> Controller for Box<C> {
    fn name(&self) -> String {
        (**self).name()
    }

    fn reset(&mut self) {
        (**self).reset();
    }

    fn act(&mut self, view: &View<'_>) -> Vec<Move> {
        (**self).act(view)
    }

    fn guard_switches(&self) -> &[guard::Switch] {
        (**self).guard_switches()
    }
}

/// A controller name that is not one of [`model_based`]'s.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ControllerError {
    /// The name as given.
    pub spec: String,
    /// The one-line message.
    pub message: String,
}

impl ControllerError {
    fn new(spec: &str, message: String) -> Self {
        Self {
            spec: spec.to_string(),
            message,
        }
    }
}

/// The model-based controller named `spec`: `hold`, `passive`, or
/// `planner[:LEAD[:sweep|:handover|:observed|:forecast]]` (LEAD epochs ahead,
/// default 2; `observed`: only what a ground station sees, the users now;
/// `forecast`: observed, and the users forecast by the family's hot-spot
/// motion; `sweep`:
/// the next UAV to quit sweeps across its place; `handover`: before a join
/// the serving UAVs wait where one slot reaches the best placement with the
/// joiner). The error is one line.
///
/// ```
/// use uavreg::control::model_based;
/// use uavreg::env::Env;
/// use uavreg::episode::run_episode;
/// use uavreg::measure::episode_score;
/// use uavreg::scenario::Scenario;
///
/// let s = Scenario::load("bringup/scenarios/quit-n4.toml".as_ref())?;
/// let p = &s.config.params;
/// let mut score = |name: &str| {
///     let mut c = model_based(name, Default::default()).expect("a controller");
///     let ep = run_episode(&mut Env::new(s.config.clone()), c.as_mut());
///     episode_score(&ep.served, p.beta, p.horizon)
/// };
/// // Moving before the quit beats reacting after it.
/// assert!(score("planner:1") > score("passive"));
/// assert!(model_based("planner:x", Default::default()).is_err());
/// # Ok::<(), uavreg::scenario::ScenarioError>(())
/// ```
pub fn model_based(
    spec: &str,
    search: optimum::SearchConfig,
) -> Result<Box<dyn Controller + Send>, ControllerError> {
    match spec {
        "hold" => Ok(Box::new(hold::Hold)),
        "passive" => Ok(Box::new(passive::Passive::new(search))),
        s if s == "planner" || s.starts_with("planner:") => {
            let mut parts = s.split(':').skip(1);
            let lead = match parts.next() {
                None => 2,
                Some(l) => l.parse().map_err(|_| {
                    ControllerError::new(
                        s,
                        format!("{s}: the lead must be a whole number of epochs"),
                    )
                })?,
            };
            let planner = planner::Planner::new(lead, search);
            match parts.next() {
                None => Ok(Box::new(planner)),
                Some("sweep") => Ok(Box::new(planner.sweeping())),
                Some("handover") => Ok(Box::new(planner.handing_over())),
                Some("observed") => Ok(Box::new(planner.observed())),
                Some("forecast") => Ok(Box::new(planner.forecasting(None))),
                Some(other) => Err(ControllerError::new(
                    s,
                    format!(
                        "{s}: unknown planner option `{other}` (expected sweep, handover, observed or forecast)"
                    ),
                )),
            }
        }
        other => Err(ControllerError::new(
            other,
            format!(
                "unknown controller `{other}` (expected hold, passive or planner[:LEAD[:sweep]])"
            ),
        )),
    }
}
