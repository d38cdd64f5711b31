//! The imitation term: the actor regressed onto the teacher's moves (the
//! warm start's loss, and kept in fine-tuning's actor loss when it weighs).

use tch::{Kind, Tensor};

use super::Learner;
use crate::env::ActionDecoding;

impl Learner {
    /// The demonstrated actions in actor space for `label` rows ([B, 3N]).
    pub(super) fn demo_actions(&self, lab: &Tensor) -> Tensor {
        let k = self.adim / 2;
        let (cos_t, sin_t, ad_t) = (
            lab.narrow(1, 0, k),
            lab.narrow(1, k, k),
            lab.narrow(1, 2 * k, k),
        );
        match self.decoding {
            ActionDecoding::Polar => {
                let alpha = sin_t.atan2(&cos_t).remainder(2.0 * std::f64::consts::PI);
                Tensor::cat(&[alpha / std::f64::consts::PI - 1.0, ad_t], 1)
            }
            ActionDecoding::Cartesian => {
                let d = (ad_t + 1.0) * 0.5;
                Tensor::cat(&[&d * cos_t, d * sin_t], 1)
            }
        }
    }

    /// The imitation loss of the actor on demonstrated states `s` ([B, sdim])
    /// with labels `label` (row-major [B, 3N]: cos α*, sin α* and the distance
    /// output a_d* = 2d*/d_max − 1 per UAV): (a_d − a_d*)², plus
    /// d*·|u(α) − u(α*)|² with u the unit vector (no seam at α = 0 ≡ 2π),
    /// plus, for hover labels only, relu(z_d − Z_HOVER)² on the distance
    /// output before its tanh. The last term matters: on the tanh output the
    /// gradient toward −1 vanishes, the actor settled at d ≈ 0.05 per slot and
    /// crept off the optimum (quit-n5: 81 → 72 served within 3 epochs).
    ///
    /// Under the cartesian decoding the label is the point (a_x*, a_y*) =
    /// d*/d_max·(cos α*, sin α*) and the loss its squared distance from the
    /// output: hovering is the zero output, nothing saturates. Returns the
    /// loss per row, [B].
    pub(super) fn imitation_loss(&self, s: &Tensor, label: &[f32]) -> Tensor {
        /// tanh(−4) = −0.99933: d ≤ 3.4e-4 units per slot.
        const Z_HOVER: f64 = -4.0;
        let n = s.size()[0];
        let k = self.adim / 2;
        let lab = Tensor::from_slice(label).view([n, 3 * k]);
        let z = self.actor.0.forward_linear(s);
        let out = z.tanh();
        if self.decoding == ActionDecoding::Cartesian {
            let target = self.demo_actions(&lab);
            return (out - target).square().mean_dim(1, false, Kind::Float);
        }
        let alpha = (out.narrow(1, 0, k) + 1.0) * std::f64::consts::PI;
        let (cos_t, sin_t, ad_t) = (
            lab.narrow(1, 0, k),
            lab.narrow(1, k, k),
            lab.narrow(1, 2 * k, k),
        );
        let d_t = (&ad_t + 1.0) * 0.5;
        let dir = (alpha.cos() - cos_t).square() + (alpha.sin() - sin_t).square();
        let hover = ad_t.le(-0.999).to_kind(Kind::Float);
        let saturate = hover * (z.narrow(1, k, k) - Z_HOVER).relu().square();
        (out.narrow(1, k, k) - &ad_t)
            .square()
            .mean_dim(1, false, Kind::Float)
            + (d_t * dir).mean_dim(1, false, Kind::Float)
            + saturate.mean_dim(1, false, Kind::Float)
    }
}
