//! The paper's measures: the accumulated user-satisfaction score SC and the
//! transition gain over passive reaction (MODEL.md, "Reference controllers
//! and measures").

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

/// The transition window and the gain of a controller over passive reaction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TransitionGain {
    /// t*: the epoch the lineup changes in the passive run.
    pub change_epoch: u32,
    /// s: epochs after t* until passive is within 1 of its final level.
    pub settle: u32,
    /// First epoch of the window, t* − 2.
    pub from: u32,
    /// Last epoch of the window, t* + s.
    pub to: u32,
    /// n̄: the passive run's mean served count over its last 10 epochs.
    pub passive_final: f64,
    /// SC of passive reaction over the window.
    pub passive_score: f64,
    /// SC of the controller over the window.
    pub score: f64,
    /// (SC_ctrl − SC_passive) / SC_passive.
    pub gain: f64,
}

/// The transition gain of `controller` over `passive` (served per epoch,
/// epoch 0 first), with `passive_changes` the lineup-change epochs of the
/// passive run; `None` when the passive run has no lineup change.
pub fn transition_gain(
    passive: &[usize],
    passive_changes: &[u32],
    controller: &[usize],
    beta: f64,
) -> Option<TransitionGain> {
    let t_star = *passive_changes.first()?;
    let last = passive.len().checked_sub(1)?;
    let tail = &passive[passive.len().saturating_sub(10)..];
    let n_bar = tail.iter().sum::<usize>() as f64 / tail.len() as f64;
    let settle = (t_star as usize..=last)
        .find(|&t| (passive[t] as f64 - n_bar).abs() <= 1.0)
        .map_or(last - t_star as usize, |t| t - t_star as usize);
    let from = (t_star as usize).saturating_sub(2);
    let to = t_star as usize + settle;
    let ps = accumulated_score(passive, beta, from, to);
    let cs = accumulated_score(controller, beta, from, to);
    Some(TransitionGain {
        change_epoch: t_star,
        settle: settle as u32,
        from: from as u32,
        to: to as u32,
        passive_final: n_bar,
        passive_score: ps,
        score: cs,
        gain: if ps > 0.0 { (cs - ps) / ps } else { 0.0 },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_by_hand() {
        // Passive: 80 until the change at epoch 5, drops to 60, climbs back to
        // 70 at epoch 8 and stays. Window 3..=8.
        let mut passive = vec![80, 80, 80, 80, 80, 60, 64, 68];
        passive.resize(25, 70);
        let mut ctrl = vec![80, 80, 80, 78, 76, 70];
        ctrl.resize(25, 70);
        let g = transition_gain(&passive, &[5], &ctrl, 2.0).unwrap();
        assert_eq!((g.change_epoch, g.settle, g.from, g.to), (5, 3, 3, 8));
        assert_eq!(g.passive_final, 70.0);
        let ps = 6400.0 + 6400.0 + 3600.0 + 4096.0 + 4624.0 + 4900.0;
        let cs = 6084.0 + 5776.0 + 4900.0 * 4.0;
        assert_eq!(g.passive_score, ps);
        assert_eq!(g.score, cs);
        assert!((g.gain - (cs - ps) / ps).abs() < 1e-15);
        assert!(transition_gain(&passive, &[], &ctrl, 2.0).is_none());
    }

    #[test]
    fn score_counts_missing_epochs_as_zero() {
        assert_eq!(accumulated_score(&[1, 2, 3], 2.0, 1, 5), 13.0);
        assert_eq!(episode_score(&[10, 1, 2], 2.0, 100), 5.0);
    }
}
