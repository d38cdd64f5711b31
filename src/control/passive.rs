//! Passive reaction, the paper's comparison (docs/model.md): each serving
//! UAV flies straight to its slot of the static
//! optimum for the UAVs serving now and the users now; the targets are
//! recomputed only when the serving set or the users change. An ascending UAV
//! climbs in place. It never acts before a change.

use super::optimum::SearchConfig;
use super::targets::{fly_toward, matched_optimum};
use super::{Controller, View};
use crate::env::{Move, Status};
use crate::model::{AccessModel, Point};

/// A serving set, the users, and the targets chosen for them.
type Situation = (Vec<bool>, Vec<Point>, Vec<Option<Point>>);

/// The passive-reaction controller.
#[derive(Debug, Clone)]
pub struct Passive {
    search: SearchConfig,
    access: Option<AccessModel>,
    serving: Vec<bool>,
    users: Vec<Point>,
    targets: Vec<Option<Point>>,
    replans: u32,
    /// With [`Passive::memoized`]: the targets of every (serving set, users)
    /// seen, kept across episodes.
    memo: Option<Vec<Situation>>,
}

impl Passive {
    /// A passive controller whose optimum search uses `search`.
    pub fn new(search: SearchConfig) -> Self {
        Self {
            search,
            access: None,
            serving: Vec::new(),
            users: Vec::new(),
            targets: Vec::new(),
            replans: 0,
            memo: None,
        }
    }

    /// The same controller, remembering its targets per (serving set, users)
    /// across episodes: in a situation seen before it flies to the targets
    /// it chose then, wherever the UAVs are now. A teacher that labels the
    /// states a student visits (DAgger) needs labels that are one function
    /// of the state; plain passive reaction re-searches from wherever the
    /// student left the UAVs. Within its first episode it is passive
    /// reaction exactly, unless a situation comes back.
    pub fn memoized(mut self) -> Self {
        self.memo = Some(Vec::new());
        self
    }

    /// How many times the targets were recomputed this episode.
    pub fn replans(&self) -> u32 {
        self.replans
    }

    fn replan(&mut self, view: &View<'_>, serving: Vec<bool>) {
        if let Some(memo) = &self.memo
            && let Some((_, _, t)) = memo
                .iter()
                .find(|m| m.0 == serving && m.1.as_slice() == view.users)
        {
            self.targets = t.clone();
            self.serving = serving;
            self.users = view.users.to_vec();
            return;
        }
        let p = &view.config.params;
        let access = self.access.get_or_insert_with(|| AccessModel::new(p));
        let idx: Vec<usize> = (0..serving.len()).filter(|&i| serving[i]).collect();
        let now: Vec<Point> = idx.iter().map(|&i| view.uavs[i].pos).collect();
        let targets = matched_optimum(access, view.users, &now, p.area_side, &self.search);
        self.targets = vec![None; view.uavs.len()];
        for (&i, t) in idx.iter().zip(targets) {
            self.targets[i] = Some(t);
        }
        self.serving = serving;
        self.users = view.users.to_vec();
        self.replans += 1;
        if let Some(memo) = &mut self.memo {
            memo.push((
                self.serving.clone(),
                self.users.clone(),
                self.targets.clone(),
            ));
        }
    }
}

impl Default for Passive {
    fn default() -> Self {
        Self::new(SearchConfig::default())
    }
}

impl Controller for Passive {
    fn name(&self) -> String {
        "passive".into()
    }

    fn reset(&mut self) {
        self.serving.clear();
        self.users.clear();
        self.targets.clear();
        self.replans = 0;
    }

    fn act(&mut self, view: &View<'_>) -> Vec<Move> {
        let serving: Vec<bool> = view
            .uavs
            .iter()
            .map(|u| u.status == Status::Serving)
            .collect();
        if serving != self.serving || view.users != self.users.as_slice() {
            self.replan(view, serving);
        }
        let d_max = view.config.params.d_max;
        view.uavs
            .iter()
            .zip(&self.targets)
            .map(|(u, t)| match t {
                Some(t) if u.status == Status::Serving => fly_toward(u.pos, *t, d_max),
                _ => Move::HOVER,
            })
            .collect()
    }
}
