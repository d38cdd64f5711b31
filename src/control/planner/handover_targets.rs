//! The planner's targets before a join when it hands over to the joiner
//! ([`handover`](crate::control::handover)).

use super::*;

impl Planner {
    /// Before a join: the targets of the set serving now (the handover's
    /// waiting placement, matched to them) and of the set after the join
    /// (the same UAVs to the serving placement, the joiner last), cached
    /// like any other targets.
    pub(super) fn prepare_handover(
        &mut self,
        view: &View<'_>,
        now: &[bool],
        change: &Option<(u32, Vec<bool>)>,
    ) {
        let Some((tc, after)) = change else { return };
        let joiners: Vec<usize> = (0..after.len()).filter(|&i| after[i] && !now[i]).collect();
        let pre = (now.to_vec(), self.users_key(view, view.epoch));
        let post = (after.clone(), self.users_key(view, *tc));
        if joiners.len() != 1 || self.cache.contains_key(&pre) || self.cache.contains_key(&post) {
            return;
        }
        let p = &view.config.params;
        self.load_users(view, *tc);
        let access = self.access.get_or_insert_with(|| AccessModel::new(p));
        let idx: Vec<usize> = (0..now.len()).filter(|&i| now[i] && after[i]).collect();
        if idx.len() + 1 != after.iter().filter(|a| **a).count() || idx.is_empty() {
            return;
        }
        let h = handover(
            access,
            &self.users,
            idx.len(),
            p.area_side,
            p.d_max,
            &HandoverSearch::default(),
        );
        if h.wait.len() != idx.len() {
            return;
        }
        let here: Vec<Point> = idx.iter().map(|&i| view.uavs[i].pos).collect();
        let slot = assign(&here, &h.wait);
        let wait: Targets = idx
            .iter()
            .zip(&slot)
            .map(|(&i, &k)| (i, h.wait[k]))
            .collect();
        let mut serve: Targets = idx
            .iter()
            .zip(&slot)
            .map(|(&i, &k)| (i, h.serve[k]))
            .collect();
        serve.push((joiners[0], h.serve[idx.len()]));
        serve.sort_by_key(|(i, _)| *i);
        self.cache.insert(pre, wait);
        self.cache.insert(post, serve);
    }
}
