//! The paper's measures: the accumulated user-satisfaction score SC and the
//! transition gain over passive reaction (docs/model.md).

use serde::Serialize;

/// SC over epochs `from..=to` of `served`: Σ n_t^β. Epochs past the end of
/// the record (an episode that terminated early) count as 0 served.
pub fn accumulated_score(served: &[usize], beta: f64, from: usize, to: usize) -> f64 {
    (from..=to)
        .map(|t| served.get(t).map_or(0.0, |&n| (n as f64).powf(beta)))
        .sum()
}

/// SC of a whole episode: Σ_{t=1}^{N_T} n_t^β, the paper's objective (epoch 0
/// is the start, before any action).
pub fn episode_score(served: &[usize], beta: f64, horizon: u32) -> f64 {
    accumulated_score(served, beta, 1, horizon as usize)
}

/// A run's settled level: its mean served count over its last 10 epochs
/// (fewer when the record is shorter; 0 for an empty one).
pub fn settled_level(served: &[usize]) -> f64 {
    let tail = &served[served.len().saturating_sub(10)..];
    tail.iter().sum::<usize>() as f64 / tail.len().max(1) as f64
}

/// How one run goes through its lineup change.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Transition {
    /// t*: the epoch its lineup changes (the quit, or a joiner's first
    /// serving epoch).
    pub change_epoch: u32,
    /// s: epochs after t* until its served count is within 1 of n̄.
    pub settle: u32,
    /// n̄: its mean served count over its last 10 epochs.
    pub final_level: f64,
}

impl Transition {
    /// The transition of the run `served` (epoch 0 first) whose lineup
    /// changes first at `changes[0]`; `None` without a change.
    pub fn of(served: &[usize], changes: &[u32]) -> Option<Self> {
        let t_star = *changes.first()? as usize;
        let last = served.len().checked_sub(1)?;
        let n_bar = settled_level(served);
        let settle = (t_star..=last)
            .find(|&t| (served[t] as f64 - n_bar).abs() <= 1.0)
            .map_or(last.saturating_sub(t_star), |t| t - t_star);
        Some(Self {
            change_epoch: t_star as u32,
            settle: settle as u32,
            final_level: n_bar,
        })
    }

    /// The epoch it has settled by, t* + s.
    pub fn settled_at(&self) -> u32 {
        self.change_epoch + self.settle
    }
}

/// The transition window and the gain of a controller over passive reaction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TransitionGain {
    /// Passive reaction's transition.
    pub passive: Transition,
    /// The controller's transition.
    pub controller: Transition,
    /// First epoch of the window, min(t*_P, t*_C) − 2.
    pub from: u32,
    /// Last epoch of the window, max(t*_P + s_P, t*_C + s_C).
    pub to: u32,
    /// SC of passive reaction over the window.
    pub passive_score: f64,
    /// SC of the controller over the window.
    pub score: f64,
    /// (SC_ctrl − SC_passive) / SC_passive.
    pub gain: f64,
}

/// The transition gain of a controller over passive reaction (served per
/// epoch, epoch 0 first, with each run's lineup-change epochs): the window
/// holds both runs' transitions, so a controller that moves its change is
/// charged for its own transition too. `None` when either run has no
/// lineup change.
pub fn transition_gain(
    passive: &[usize],
    passive_changes: &[u32],
    controller: &[usize],
    controller_changes: &[u32],
    beta: f64,
) -> Option<TransitionGain> {
    let tp = Transition::of(passive, passive_changes)?;
    let tc = Transition::of(controller, controller_changes)?;
    let from = tp.change_epoch.min(tc.change_epoch).saturating_sub(2);
    let to = tp.settled_at().max(tc.settled_at());
    let ps = accumulated_score(passive, beta, from as usize, to as usize);
    let cs = accumulated_score(controller, beta, from as usize, to as usize);
    Some(TransitionGain {
        passive: tp,
        controller: tc,
        from,
        to,
        passive_score: ps,
        score: cs,
        gain: if ps > 0.0 { (cs - ps) / ps } else { 0.0 },
    })
}

impl TransitionGain {
    /// The largest possible gain over this window: a controller that serves
    /// `before` (the static optimum of the UAVs serving before the change)
    /// until the later of the two change epochs and `after` (that of the
    /// UAVs serving after it) from then on.
    pub fn bound(&self, before: usize, after: usize, beta: f64) -> f64 {
        let change = self.passive.change_epoch.max(self.controller.change_epoch);
        let best: f64 = (self.from..=self.to)
            .map(|t| (if t < change { before } else { after }) as f64)
            .map(|n| n.powf(beta))
            .sum();
        if self.passive_score > 0.0 {
            (best - self.passive_score) / self.passive_score
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_by_hand() {
        // Passive: 80 until the change at epoch 5, drops to 60, climbs back to
        // 70 at epoch 8 and stays. The controller changes at the same epoch
        // and has settled at once. Window 3..=8.
        let mut passive = vec![80, 80, 80, 80, 80, 60, 64, 68];
        passive.resize(25, 70);
        let mut ctrl = vec![80, 80, 80, 78, 76, 70];
        ctrl.resize(25, 70);
        let g = transition_gain(&passive, &[5], &ctrl, &[5], 2.0).unwrap();
        assert_eq!((g.passive.change_epoch, g.passive.settle), (5, 3));
        assert_eq!((g.controller.change_epoch, g.controller.settle), (5, 0));
        assert_eq!((g.from, g.to), (3, 8));
        assert_eq!(g.passive.final_level, 70.0);
        let ps = 6400.0 + 6400.0 + 3600.0 + 4096.0 + 4624.0 + 4900.0;
        let cs = 6084.0 + 5776.0 + 4900.0 * 4.0;
        assert_eq!(g.passive_score, ps);
        assert_eq!(g.score, cs);
        assert!((g.gain - (cs - ps) / ps).abs() < 1e-15);
        assert!(transition_gain(&passive, &[], &ctrl, &[5], 2.0).is_none());
        // The bound: 80 until 5, 70 from then on.
        let best = 2.0 * 6400.0 + 4.0 * 4900.0;
        assert!((g.bound(80, 70, 2.0) - (best - ps) / ps).abs() < 1e-15);
    }

    #[test]
    fn a_delayed_change_is_charged() {
        // Passive quits at 5 and is back at 70 by 6. The controller keeps
        // 80 until 10, then drops to 50 and climbs back to 70 by 13: the
        // window runs 3..=13, so its own slump counts.
        let mut passive = vec![80, 80, 80, 80, 80, 60];
        passive.resize(30, 70);
        let mut ctrl = vec![80; 10];
        ctrl.extend([50, 55, 60]);
        ctrl.resize(30, 70);
        let g = transition_gain(&passive, &[5], &ctrl, &[10], 2.0).unwrap();
        assert_eq!((g.from, g.to), (3, 13));
        assert_eq!(g.controller.settle, 3);
        let ps = 2.0 * 6400.0 + 3600.0 + 8.0 * 4900.0;
        let cs = 7.0 * 6400.0 + 2500.0 + 3025.0 + 3600.0 + 4900.0;
        assert_eq!((g.passive_score, g.score), (ps, cs));
        // A passive-only window (3..=6) would have seen 4 epochs of 80 and
        // no slump: the gain it reports is larger.
        let narrow =
            (4.0 * 6400.0 - (2.0 * 6400.0 + 3600.0 + 4900.0)) / (2.0 * 6400.0 + 3600.0 + 4900.0);
        assert!(g.gain < narrow, "{} vs {narrow}", g.gain);
        // Bound: 80 until the later change (10), 70 after.
        let best = 7.0 * 6400.0 + 4.0 * 4900.0;
        assert!((g.bound(80, 70, 2.0) - (best - ps) / ps).abs() < 1e-15);
    }

    #[test]
    fn score_counts_missing_epochs_as_zero() {
        assert_eq!(accumulated_score(&[1, 2, 3], 2.0, 1, 5), 13.0);
        assert_eq!(episode_score(&[10, 1, 2], 2.0, 100), 5.0);
    }
}
