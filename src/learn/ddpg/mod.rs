//! The DDPG learner (Lillicrap et al.; paper, section "Preliminaries"): actor
//! μ, critic Q, their targets μ', Q', Adam, soft target updates; with `td3`
//! the TD3 variant (Fujimoto et al. 2018): twin critics, target policy
//! smoothing and delayed actor updates. The imitation term of the warm start
//! can stay in the actor's loss, decayed and Q-filtered (`imitation`); a
//! checkpoint reads and restores the whole learner (`state`).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use tch::{Device, Kind, Tensor, nn};

mod imitation;
mod state;

pub use state::LearnerState;

use super::adam::Adam;
use super::config::TrainConfig;
use super::error::TrainError;
use super::nets::{ActorNet, CriticNet};
use super::replay::Batch;
use crate::env::ActionDecoding;
use crate::policy::ActorWeights;

fn torch(e: tch::TchError) -> TrainError {
    TrainError::Torch(e.to_string())
}

/// Makes this thread's SSE arithmetic flush denormal floats to zero (FTZ and
/// DAZ): after the warm start, tiny weights made every update several times
/// slower. tch does not expose torch's own switch, so the host trains on one
/// torch thread (this one) with the flags set.
fn set_flush_to_zero() {
    #[cfg(target_arch = "x86_64")]
    #[allow(deprecated)]
    // SAFETY: only sets the FTZ (bit 15) and DAZ (bit 6) flags of this
    // thread's MXCSR; no memory is touched.
    unsafe {
        use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
        _mm_setcsr(_mm_getcsr() | 0x8040);
    }
    tch::set_num_threads(1);
}

/// Runs `f` with torch's global generator seeded by `seed`, holding it
/// alone: networks are initialised from that one generator, and two learners
/// made at once on two threads (parallel tests, two runs in one process)
/// would otherwise take each other's draws.
pub fn seeded<T>(seed: u64, f: impl FnOnce() -> T) -> T {
    static TORCH_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _held = TORCH_RNG
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    tch::manual_seed(seed as i64);
    f()
}

/// Losses of one update.
#[derive(Debug, Clone, Copy, Default)]
pub struct Losses {
    /// Critic's mean squared TD error.
    pub critic: f64,
    /// Actor's −Q(s, μ(s)) mean.
    pub actor: f64,
}

/// The host's networks and optimisers.
pub struct Learner {
    actor_vs: nn::VarStore,
    critic_vs: nn::VarStore,
    actor_t_vs: nn::VarStore,
    critic_t_vs: nn::VarStore,
    actor: ActorNet,
    critic: CriticNet,
    actor_t: ActorNet,
    critic_t: CriticNet,
    actor_opt: Adam,
    critic_opt: Adam,
    /// TD3's target-smoothing noise, drawn here rather than from torch's
    /// generator so that a checkpoint can hold its state.
    rng: ChaCha8Rng,
    /// TD3's second critic: its store, network, target and optimiser.
    twin: Option<Twin>,
    tau: f64,
    decoding: ActionDecoding,
    policy_delay: u64,
    target_noise: f64,
    target_noise_clip: f64,
    critic_warmup: u64,
    q_filter: bool,
    bc_decay: f64,
    action_l2: f64,
    sdim: i64,
    adim: i64,
    updates: u64,
}

impl std::fmt::Debug for Learner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Learner")
            .field("updates", &self.updates)
            .finish()
    }
}

/// TD3's second critic.
struct Twin {
    vs: nn::VarStore,
    t_vs: nn::VarStore,
    net: CriticNet,
    t_net: CriticNet,
    opt: Adam,
}

fn soft_update(target: &mut nn::VarStore, source: &nn::VarStore, tau: f64) {
    let src = source.variables();
    tch::no_grad(|| {
        for (name, mut t) in target.variables() {
            let s = &src[&name];
            t.copy_(&(&t * (1.0 - tau) + s * tau));
        }
    });
}

impl Learner {
    /// Fresh networks for `sdim` → `adim`, seeded by `cfg.seed`.
    pub fn new(cfg: &TrainConfig, sdim: usize, adim: usize) -> Result<Self, TrainError> {
        seeded(cfg.seed, || Self::build(cfg, sdim, adim))
    }

    fn build(cfg: &TrainConfig, sdim: usize, adim: usize) -> Result<Self, TrainError> {
        set_flush_to_zero();
        let dev = Device::Cpu;
        let actor_vs = nn::VarStore::new(dev);
        let critic_vs = nn::VarStore::new(dev);
        let mut actor_t_vs = nn::VarStore::new(dev);
        let mut critic_t_vs = nn::VarStore::new(dev);
        let actor = ActorNet::new(&actor_vs.root(), sdim, &cfg.hidden, adim);
        let critic = CriticNet::new(&critic_vs.root(), sdim, &cfg.hidden, adim);
        let actor_t = ActorNet::new(&actor_t_vs.root(), sdim, &cfg.hidden, adim);
        let critic_t = CriticNet::new(&critic_t_vs.root(), sdim, &cfg.hidden, adim);
        actor_t_vs.copy(&actor_vs).map_err(torch)?;
        critic_t_vs.copy(&critic_vs).map_err(torch)?;
        let actor_opt = Adam::new(&actor_vs, cfg.actor_lr, cfg.l2);
        let critic_opt = Adam::new(&critic_vs, cfg.critic_lr, cfg.l2);
        let twin = if cfg.td3 {
            let vs = nn::VarStore::new(dev);
            let mut t_vs = nn::VarStore::new(dev);
            let net = CriticNet::new(&vs.root(), sdim, &cfg.hidden, adim);
            let t_net = CriticNet::new(&t_vs.root(), sdim, &cfg.hidden, adim);
            t_vs.copy(&vs).map_err(torch)?;
            let opt = Adam::new(&vs, cfg.critic_lr, cfg.l2);
            Some(Twin {
                vs,
                t_vs,
                net,
                t_net,
                opt,
            })
        } else {
            None
        };
        Ok(Self {
            actor_vs,
            critic_vs,
            actor_t_vs,
            critic_t_vs,
            actor,
            critic,
            actor_t,
            critic_t,
            actor_opt,
            critic_opt,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x7A26),
            twin,
            tau: cfg.tau,
            decoding: cfg.decoding,
            policy_delay: if cfg.td3 { cfg.policy_delay } else { 1 },
            target_noise: if cfg.td3 { cfg.target_noise } else { 0.0 },
            target_noise_clip: cfg.target_noise_clip,
            critic_warmup: cfg.critic_warmup,
            q_filter: cfg.q_filter,
            bc_decay: cfg.bc_decay,
            action_l2: cfg.action_l2,
            sdim: sdim as i64,
            adim: adim as i64,
            updates: 0,
        })
    }

    /// Sets the actor's learning rate.
    pub fn set_actor_lr(&mut self, lr: f64) {
        self.actor_opt.set_lr(lr);
    }

    /// Sets the actor's L2 factor (Adam weight decay).
    pub fn set_actor_l2(&mut self, l2: f64) {
        self.actor_opt.set_weight_decay(l2);
    }

    /// Gradient updates made so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The target policy's action at `s2`: μ'(s') under DDPG; under TD3
    /// μ'(s') plus Gaussian noise (sd `target_noise`) clipped to
    /// ±`target_noise_clip`, then clamped to [−1, 1] (target policy
    /// smoothing).
    pub fn target_action(&mut self, s2: &Tensor) -> Tensor {
        let a2 = tch::no_grad(|| self.actor_t.forward(s2));
        if self.target_noise <= 0.0 {
            return a2;
        }
        let c = self.target_noise_clip;
        let z: Vec<f32> = (0..a2.numel())
            .map(|_| {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                (z * self.target_noise).clamp(-c, c) as f32
            })
            .collect();
        let eps = Tensor::from_slice(&z).view(a2.size().as_slice());
        (a2 + eps).clamp(-1.0, 1.0)
    }

    /// Each target critic's Q'(s, a), [B, 1] each: one under DDPG, two
    /// under TD3.
    pub fn target_critics(&self, s: &Tensor, a: &Tensor) -> Vec<Tensor> {
        tch::no_grad(|| {
            let mut q = vec![self.critic_t.forward(s, a)];
            if let Some(t) = &self.twin {
                q.push(t.t_net.forward(s, a));
            }
            q
        })
    }

    /// The TD target y = r + discount·min_j Q'_j(s', ã'), ã' =
    /// [`Learner::target_action`], for rewards `r`, bootstrap factors `disc`
    /// and next states `s2` ([B, 1], [B, 1], [B, sdim]).
    pub fn td_target(&mut self, r: &Tensor, disc: &Tensor, s2: &Tensor) -> Tensor {
        let a2 = self.target_action(s2);
        let q = self
            .target_critics(s2, &a2)
            .into_iter()
            .reduce(|a, b| a.minimum(&b))
            .expect("at least one critic");
        r + disc * q
    }

    /// The critics' TD step on `b` toward [`Learner::td_target`]. Returns the
    /// (first) critic's loss.
    fn critic_step(&mut self, b: &Batch) -> f64 {
        let n = b.r.len() as i64;
        let s = Tensor::from_slice(&b.s).view([n, self.sdim]);
        let a = Tensor::from_slice(&b.a).view([n, self.adim]);
        let r = Tensor::from_slice(&b.r).view([n, 1]);
        let s2 = Tensor::from_slice(&b.s2).view([n, self.sdim]);
        let disc = Tensor::from_slice(&b.discount).view([n, 1]);
        let y = self.td_target(&r, &disc, &s2);
        let loss = (self.critic.forward(&s, &a) - &y)
            .square()
            .mean(Kind::Float);
        self.critic_opt.backward_step(&loss);
        if let Some(t) = &mut self.twin {
            let l2 = (t.net.forward(&s, &a) - &y).square().mean(Kind::Float);
            t.opt.backward_step(&l2);
        }
        loss.double_value(&[])
    }

    /// One update on `b`: the critics' TD step; then, past the critic
    /// warm-up and on every `policy_delay`-th update, the actor along
    /// ∇_a Q(s, μ(s)) — plus `weight`·bc_decay^updates × the imitation loss
    /// on a demonstrated batch when `demos` is given (DDPG from
    /// demonstrations; with `q_filter` only on rows where
    /// Q(s, a_demo) > Q(s, μ(s))) — and θ' ← τθ + (1 − τ)θ'.
    pub fn update(&mut self, b: &Batch, demos: Option<(&Batch, &[f32], f64)>) -> Losses {
        let critic = self.critic_step(b);
        self.updates += 1;
        let warming = self.updates <= self.critic_warmup;
        let actor_turn = !warming && self.updates.is_multiple_of(self.policy_delay);
        let mut actor = 0.0;
        if actor_turn {
            let n = b.r.len() as i64;
            let s = Tensor::from_slice(&b.s).view([n, self.sdim]);
            let mu = self.actor.forward(&s);
            let q = self.critic.forward(&s, &mu);
            // TD3+BC (Fujimoto & Gu 2021): λ = 1 / mean|Q| keeps the
            // imitation weight's meaning as Q's scale changes.
            let lambda = if demos.is_some() {
                1.0 / q.abs().mean(Kind::Float).double_value(&[]).max(1e-6)
            } else {
                1.0
            };
            let mut actor_loss = -q.mean(Kind::Float) * lambda;
            if self.action_l2 > 0.0 {
                actor_loss += mu.square().mean(Kind::Float) * self.action_l2;
            }
            if let Some((d, label, weight)) = demos {
                let m = d.r.len() as i64;
                let ds = Tensor::from_slice(&d.s).view([m, self.sdim]);
                let per_row = self.imitation_loss(&ds, label);
                let w = weight * self.bc_decay.powf(self.updates as f64);
                let bc = if self.q_filter {
                    let lab = Tensor::from_slice(label).view([m, 3 * (self.adim / 2)]);
                    let mask = tch::no_grad(|| {
                        let qd = self.critic.forward(&ds, &self.demo_actions(&lab));
                        let qp = self.critic.forward(&ds, &self.actor.forward(&ds));
                        qd.gt_tensor(&qp).to_kind(Kind::Float).view([m])
                    });
                    (per_row * mask).mean(Kind::Float)
                } else {
                    per_row.mean(Kind::Float)
                };
                actor_loss += bc * w;
            }
            // Only the actor's parameters step; the critic's gradients from
            // this pass are cleared by its next backward_step.
            self.actor_opt.backward_step(&actor_loss);
            soft_update(&mut self.actor_t_vs, &self.actor_vs, self.tau);
            actor = actor_loss.double_value(&[]);
        }
        soft_update(&mut self.critic_t_vs, &self.critic_vs, self.tau);
        if let Some(t) = &mut self.twin {
            soft_update(&mut t.t_vs, &t.vs, self.tau);
        }
        Losses { critic, actor }
    }

    /// A warm-start update: the critics' TD step and the actor regressed
    /// onto the demonstrations only (the actor's target follows it exactly).
    pub fn bc_update(&mut self, b: &Batch, label: &[f32]) -> Losses {
        let critic = self.critic_step(b);
        let n = b.r.len() as i64;
        let s = Tensor::from_slice(&b.s).view([n, self.sdim]);
        let actor_loss = self.imitation_loss(&s, label).mean(Kind::Float);
        self.actor_opt.backward_step(&actor_loss);
        soft_update(&mut self.actor_t_vs, &self.actor_vs, 1.0);
        soft_update(&mut self.critic_t_vs, &self.critic_vs, self.tau);
        if let Some(t) = &mut self.twin {
            soft_update(&mut t.t_vs, &t.vs, self.tau);
        }
        Losses {
            critic,
            actor: actor_loss.double_value(&[]),
        }
    }

    /// Sets the actor's output layer (and its target's) to zero: the
    /// actor then outputs 0, which a residual policy reads as "no
    /// correction", so the untrained policy is its base.
    pub fn zero_actor_output(&mut self) -> Result<(), TrainError> {
        self.actor.0.zero_last();
        self.actor_t_vs.copy(&self.actor_vs).map_err(torch)
    }

    /// The actor's current weights.
    pub fn actor_weights(&self) -> ActorWeights {
        self.actor.0.export()
    }

    /// μ(s) computed by tch for normalised states `s` (row-major [B, sdim]).
    pub fn actor_forward(&self, s: &[f32]) -> Vec<f32> {
        let n = (s.len() as i64) / self.sdim;
        let t = tch::no_grad(|| {
            self.actor
                .forward(&Tensor::from_slice(s).view([n, self.sdim]))
        });
        Vec::<f32>::try_from(t.flatten(0, -1)).expect("f32 output")
    }

    /// The critic's variable store (for checks).
    pub fn critic_vs(&self) -> &nn::VarStore {
        &self.critic_vs
    }
}
