//! The sweep of the next UAV to quit: which UAV, along which axis, and
//! each slot's move.

use super::*;

/// The serving UAV that quits first at hover consumption within the
/// horizon.
pub(super) fn next_to_quit(view: &View<'_>, hover: f64) -> Option<usize> {
    let p = &view.config.params;
    let t = view.epoch;
    view.uavs
        .iter()
        .enumerate()
        .filter(|(_, u)| u.status == Status::Serving)
        .map(|(i, u)| {
            (
                i,
                t + ((u.energy - p.e_thre) / hover).ceil().max(1.0) as u32,
            )
        })
        .filter(|&(_, q)| q <= p.horizon)
        .min_by_key(|&(_, q)| q)
        .map(|(i, _)| i)
}

impl Planner {
    /// The sweep axis for UAV `i` placed at `targets` over the users of
    /// `users_epoch`: of 7 directions (k·π/8, k = 1..7), the one whose two
    /// sweep ends (±d_max/2) inside the area keep the most users served at the
    /// worse end. The east–west axis (k = 0) is left out: flying east is
    /// α = 0 ≡ 2π, where the actor's α = π(a + 1) needs a saturated tanh
    /// (a = ±1), and an actor imitating an east–west sweep did not learn it
    /// (quit-n6: imitation loss 0.30, the sweeper hovered).
    pub(super) fn axis_for(
        &mut self,
        view: &View<'_>,
        set: &[bool],
        users_epoch: u32,
        targets: &Targets,
        i: usize,
    ) -> Point {
        let key = ((set.to_vec(), self.users_key(view, users_epoch)), i);
        if let Some(a) = self.axes.get(&key) {
            return *a;
        }
        let p = &view.config.params;
        self.load_users(view, users_epoch);
        let access = self.access.get_or_insert_with(|| AccessModel::new(p));
        let half = p.d_max / 2.0;
        let centre = targets.iter().find(|(j, _)| *j == i).map(|(_, q)| *q);
        let mut best = (i64::MIN, Point::new(1.0, 0.0));
        if let Some(q) = centre {
            let mut eval = crate::model::Evaluator::new();
            for k in 1..8 {
                let ang = std::f64::consts::PI * f64::from(k) / 8.0;
                let u = Point::new(ang.cos(), ang.sin());
                let ends = [
                    Point::new(q.x + half * u.x, q.y + half * u.y),
                    Point::new(q.x - half * u.x, q.y - half * u.y),
                ];
                if !ends.iter().all(|e| e.inside_square(p.area_side)) {
                    continue;
                }
                let worst = ends
                    .iter()
                    .map(|e| {
                        let pos: Vec<Point> = targets
                            .iter()
                            .map(|(j, t)| if *j == i { *e } else { *t })
                            .collect();
                        eval.served(access, &pos, &self.users) as i64
                    })
                    .min()
                    .unwrap_or(0);
                if worst > best.0 {
                    best = (worst, u);
                }
            }
        }
        self.axes.insert(key, best.1);
        best.1
    }
}

/// One slot of a sweep across `centre` along `axis` between the ends
/// centre ± d_max/2: from the + half of the sweep (the side of the
/// perpendicular through `centre` that the + end is on) to the − end,
/// otherwise to the + end. The rule only looks at which side `pos` is on, so
/// a UAV a little off the line or past an end (exploration noise, an actor
/// imitating it) still gets a consistent label: fly to the far end.
pub(super) fn sweep_step(pos: Point, centre: Point, axis: Point, d_max: f64) -> Move {
    let half = d_max / 2.0;
    let along = (pos.x - centre.x) * axis.x + (pos.y - centre.y) * axis.y;
    let plus = Point::new(centre.x + half * axis.x, centre.y + half * axis.y);
    let minus = Point::new(centre.x - half * axis.x, centre.y - half * axis.y);
    if along > 1e-9 {
        fly_toward(pos, minus, d_max)
    } else {
        fly_toward(pos, plus, d_max)
    }
}
