//! Trained policies, usable without libtorch: the actor's forward pass with
//! nalgebra ([`actor`]) and the policy file format ([`file`](mod@file)).

pub mod actor;
pub mod file;

pub use actor::{Actor, ActorWeights, LayerWeights, Normalization};
pub use file::{EdgeRule, Policy, PolicyMeta};
