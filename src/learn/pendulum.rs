//! Gymnasium's `Pendulum-v1`, ported: a task that is not ours, on which the
//! trainer's DDPG and TD3 are checked against CleanRL's
//! (`learn::pendulum_run`). `tests/pendulum.rs` compares it step by step
//! with PyPI `gymnasium` on random actions.
//!
//! The state is the angle θ (0 upright) and the angular velocity θ̇; the
//! observation is (cos θ, sin θ, θ̇); the action a torque u ∈ [−2, 2]. Each
//! step of dt = 0.05 s costs norm(θ)² + 0.1 θ̇² + 0.001 u² (the reward is
//! its negative) and then moves
//!
//! ```text
//! θ̇' = clip(θ̇ + (3g/(2l) sin θ + 3/(m l²) u) dt, −8, 8)
//! θ'  = θ + θ̇' dt
//! ```
//!
//! with g = 10, m = l = 1. Episodes are truncated after 200 steps (never
//! terminated). A reset draws θ ∈ [−π, π] and θ̇ ∈ [−1, 1] uniformly.
//!
//! ```
//! use uavreg::learn::pendulum::Pendulum;
//! let mut p = Pendulum::at(0.0, 0.0); // upright and still
//! let s = p.step(0.0);
//! assert_eq!(s.reward, 0.0);
//! assert_eq!(s.observation, [1.0, 0.0, 0.0]);
//! ```

use rand::Rng;

/// Largest |θ̇|, rad/s.
pub const MAX_SPEED: f64 = 8.0;
/// Largest |u|.
pub const MAX_TORQUE: f64 = 2.0;
/// Step length, s.
pub const DT: f64 = 0.05;
/// Gravity (Gymnasium's default `g`).
pub const G: f64 = 10.0;
/// Steps before truncation (Gymnasium's `TimeLimit`).
pub const MAX_STEPS: usize = 200;

/// One step's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// (cos θ, sin θ, θ̇) after the step.
    pub observation: [f64; 3],
    /// −cost of the state and torque before the step.
    pub reward: f64,
    /// Whether the time limit ended the episode.
    pub truncated: bool,
}

/// The pendulum's state and step count.
#[derive(Debug, Clone, PartialEq)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
    steps: usize,
}

/// θ wrapped into [−π, π) as Gymnasium's `angle_normalize`:
/// ((x + π) mod 2π) − π, the modulo taking the divisor's sign (Python's %).
pub fn angle_normalize(x: f64) -> f64 {
    use std::f64::consts::PI;
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    /// A pendulum at angle `theta` with velocity `theta_dot`.
    pub fn at(theta: f64, theta_dot: f64) -> Self {
        Self {
            theta,
            theta_dot,
            steps: 0,
        }
    }

    /// A reset: θ ~ U[−π, π], θ̇ ~ U[−1, 1].
    pub fn reset(rng: &mut impl Rng) -> Self {
        use std::f64::consts::PI;
        Self::at(rng.random_range(-PI..=PI), rng.random_range(-1.0..=1.0))
    }

    /// (cos θ, sin θ, θ̇).
    pub fn observation(&self) -> [f64; 3] {
        [self.theta.cos(), self.theta.sin(), self.theta_dot]
    }

    /// (θ, θ̇).
    pub fn state(&self) -> (f64, f64) {
        (self.theta, self.theta_dot)
    }

    /// One step with torque `u` (clipped to ±[`MAX_TORQUE`]).
    pub fn step(&mut self, u: f64) -> Step {
        let u = u.clamp(-MAX_TORQUE, MAX_TORQUE);
        let (th, thdot) = (self.theta, self.theta_dot);
        // Gymnasium's operations in its order, so that the two agree to the
        // bit: numpy's `x**2` is the C library's pow(x, 2), which is not
        // always x·x (glibc, θ̇ = −2.2299499071893076: 4.972676588573601
        // against x·x = …602). The exponent goes through `black_box` so
        // that the compiler cannot turn pow(x, 2) into x·x.
        let sq = |x: f64| x.powf(std::hint::black_box(2.0));
        let cost = sq(angle_normalize(th)) + 0.1 * sq(thdot) + 0.001 * sq(u);
        let new_thdot =
            (thdot + (3.0 * G / 2.0 * th.sin() + 3.0 * u) * DT).clamp(-MAX_SPEED, MAX_SPEED);
        self.theta = th + new_thdot * DT;
        self.theta_dot = new_thdot;
        self.steps += 1;
        Step {
            observation: self.observation(),
            reward: -cost,
            truncated: self.steps >= MAX_STEPS,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_wrap_as_pythons_modulo() {
        use std::f64::consts::PI;
        assert!((angle_normalize(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((angle_normalize(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert_eq!(angle_normalize(0.25), 0.25);
    }

    #[test]
    fn hanging_down_costs_pi_squared_and_the_limit_truncates() {
        let mut p = Pendulum::at(std::f64::consts::PI, 0.0);
        let s = p.step(0.0);
        assert!((s.reward + std::f64::consts::PI.powi(2)).abs() < 1e-9);
        let last = (1..MAX_STEPS).map(|_| p.step(2.0)).last().unwrap();
        assert!(last.truncated);
    }
}
