//! Trained policies, usable without libtorch: the actor's forward pass with
//! nalgebra ([`actor`]) and the policy file format ([`file`](mod@file)).

pub mod actor;
pub mod error;
pub mod file;
pub mod schedule;

pub use actor::{Actor, ActorWeights, LayerWeights, Normalization};
pub use error::{PolicyError, WeightsError};
pub use file::{EdgeRule, Policy, PolicyMeta};
pub use schedule::{Schedule, ScheduleError, Stage, Until};
