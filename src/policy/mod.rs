//! Trained policies, usable without libtorch: the actor's forward pass with
//! nalgebra ([`actor`]), the policy file format ([`file`](mod@file)) and
//! the names of a policy's files ([`artifacts`]).

pub mod actor;
pub mod artifacts;
pub mod error;
pub mod file;
pub mod schedule;
pub mod tensors;

pub use actor::{Actor, ActorWeights, LayerWeights, Normalization};
pub use artifacts::Artifacts;
pub use error::{PolicyError, WeightsError};
pub use file::{EdgeRule, Policy, PolicyMeta, sha256_hex};
pub use schedule::{Schedule, ScheduleError, Stage, Until};
