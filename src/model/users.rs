//! Ground users: hot spots around moving centres plus uniform users
//! (docs/model.md; paper, section "Dynamic User Distribution").

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::geometry::Point;

/// How a crowd is drawn: hot spots, their spread and the uniform remainder.
#[derive(Debug, Clone, PartialEq)]
pub struct CrowdLayout {
    /// Side of the square area, units.
    pub area_side: f64,
    /// Hot-spot centres at snapshot 1.
    pub centres: Vec<Point>,
    /// Users per hot spot, in the order of `centres`.
    pub spot_counts: Vec<usize>,
    /// Gaussian spread σ of a hot spot, units.
    pub sigma: f64,
    /// Users spread uniformly over the area.
    pub uniform: usize,
    /// Seed of the draw.
    pub seed: u64,
}

/// How the hot spots move: snapshot 1 at the start centres, the last one at
/// `gather_distance` from the gather point, the others evenly between; the
/// horizon is cut into segments of `segment_epochs`, segment j showing
/// snapshot `schedule[j]` (1-based).
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Where the spots gather (the area's centre).
    pub gather_point: Point,
    /// Distance from the gather point at which a spot stops, units.
    pub gather_distance: f64,
    /// Number of snapshots (4 in the paper).
    pub snapshots: usize,
    /// Snapshot shown in each segment, 1-based.
    pub schedule: Vec<usize>,
    /// Epochs per segment.
    pub segment_epochs: u32,
}

impl Default for Motion {
    fn default() -> Self {
        Self {
            gather_point: Point::new(5.0, 5.0),
            gather_distance: 1.0,
            snapshots: 4,
            schedule: vec![1, 2, 3, 4, 4, 4, 4, 3, 2, 1],
            segment_epochs: 10,
        }
    }
}

/// Centre of hot spot `start` at `snapshot` (0-based): snapshot 0 is `start`,
/// the last is `gather_distance` from the gather point on the line from
/// `start` to it, the others evenly in between.
pub fn spot_centre(start: Point, motion: &Motion, snapshot: usize) -> Point {
    let g = motion.gather_point;
    let d = start.dist(g);
    let end = if d <= motion.gather_distance || d == 0.0 {
        start
    } else {
        let f = motion.gather_distance / d;
        Point::new(g.x + (start.x - g.x) * f, g.y + (start.y - g.y) * f)
    };
    let last = motion.snapshots.saturating_sub(1).max(1) as f64;
    let s = snapshot as f64 / last;
    Point::new(
        start.x + (end.x - start.x) * s,
        start.y + (end.y - start.y) * s,
    )
}

/// The users of a scenario over the episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Crowd {
    /// Positions at snapshot 1 (epoch 0).
    base: Vec<Point>,
    /// Hot spot of each user (index into `traces`), `None` for uniform users.
    spot: Vec<Option<usize>>,
    /// Per hot spot, its centre at each snapshot.
    traces: Vec<Vec<Point>>,
    /// The motion of the spots, when they move.
    motion: Option<Motion>,
}

impl Crowd {
    /// Draws a crowd: the hot-spot users first (spot by spot, each Gaussian
    /// around its centre, a draw outside the area drawn again), then the
    /// uniform ones. The same layout and seed give the same users.
    pub fn generate(layout: &CrowdLayout) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(layout.seed);
        let normal = Normal::new(0.0, layout.sigma).expect("sigma validated > 0");
        let mut base = Vec::new();
        let mut spot = Vec::new();
        for (s, (centre, &count)) in layout.centres.iter().zip(&layout.spot_counts).enumerate() {
            for _ in 0..count {
                let p = loop {
                    let p = Point::new(
                        centre.x + normal.sample(&mut rng),
                        centre.y + normal.sample(&mut rng),
                    );
                    if p.inside_square(layout.area_side) {
                        break p;
                    }
                };
                base.push(p);
                spot.push(Some(s));
            }
        }
        for _ in 0..layout.uniform {
            let x = rng.random_range(0.0..layout.area_side);
            let y = rng.random_range(0.0..layout.area_side);
            base.push(Point::new(x, y));
            spot.push(None);
        }
        Self {
            base,
            spot,
            traces: layout.centres.iter().map(|c| vec![*c]).collect(),
            motion: None,
        }
    }

    /// A crowd of fixed users at `points`.
    pub fn fixed(points: Vec<Point>) -> Self {
        let n = points.len();
        Self {
            base: points,
            spot: vec![None; n],
            traces: Vec::new(),
            motion: None,
        }
    }

    /// Makes the hot spots move as `motion` says.
    pub fn with_motion(mut self, motion: Motion) -> Self {
        self.traces = self
            .traces
            .iter()
            .map(|t| {
                (0..motion.snapshots)
                    .map(|k| spot_centre(t[0], &motion, k))
                    .collect()
            })
            .collect();
        self.motion = Some(motion);
        self
    }

    /// Number of users N_u.
    pub fn len(&self) -> usize {
        self.base.len()
    }

    /// Whether the crowd has no users.
    pub fn is_empty(&self) -> bool {
        self.base.is_empty()
    }

    /// Whether the users move.
    pub fn is_dynamic(&self) -> bool {
        self.motion.is_some()
    }

    /// Users at epoch 0.
    pub fn initial(&self) -> &[Point] {
        &self.base
    }

    /// Snapshot (0-based) shown at `epoch`; 0 for static crowds. Epochs past
    /// the last segment keep the last segment's snapshot.
    pub fn snapshot_at(&self, epoch: u32) -> usize {
        match &self.motion {
            None => 0,
            Some(m) => {
                let seg = (epoch / m.segment_epochs.max(1)) as usize;
                let seg = seg.min(m.schedule.len().saturating_sub(1));
                m.schedule.get(seg).map_or(0, |s| s.saturating_sub(1))
            }
        }
    }

    /// Hot-spot centres shown at `epoch`.
    pub fn centres_at(&self, epoch: u32) -> Vec<Point> {
        let k = self.snapshot_at(epoch);
        self.traces.iter().map(|t| t[k.min(t.len() - 1)]).collect()
    }

    /// Writes the users' positions at `epoch` into `out`: a hot-spot user keeps
    /// its offset from its spot's centre, uniform users stay put.
    pub fn positions_at(&self, epoch: u32, out: &mut Vec<Point>) {
        out.clear();
        if self.motion.is_none() {
            out.extend_from_slice(&self.base);
            return;
        }
        let k = self.snapshot_at(epoch);
        for (p, s) in self.base.iter().zip(&self.spot) {
            match s {
                None => out.push(*p),
                Some(s) => {
                    let t = &self.traces[*s];
                    let c = t[k];
                    out.push(Point::new(p.x - t[0].x + c.x, p.y - t[0].y + c.y));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> CrowdLayout {
        CrowdLayout {
            area_side: 10.0,
            centres: vec![
                Point::new(2.0, 2.0),
                Point::new(2.0, 8.0),
                Point::new(8.0, 2.0),
                Point::new(8.0, 8.0),
            ],
            spot_counts: vec![18, 17, 18, 17],
            sigma: 1.1,
            uniform: 30,
            seed: 7,
        }
    }

    #[test]
    fn generation_is_seeded_and_inside() {
        let a = Crowd::generate(&layout());
        let b = Crowd::generate(&layout());
        assert_eq!(a, b);
        assert_eq!(a.len(), 100);
        assert!(a.initial().iter().all(|p| p.inside_square(10.0)));
        let mut other = layout();
        other.seed = 8;
        assert_ne!(Crowd::generate(&other).initial(), a.initial());
    }

    #[test]
    fn snapshot_four_is_one_unit_from_the_centre() {
        let m = Motion::default();
        let c = spot_centre(Point::new(2.0, 2.0), &m, 3);
        assert!((c.dist(Point::new(5.0, 5.0)) - 1.0).abs() < 1e-12);
        let c1 = spot_centre(Point::new(2.0, 2.0), &m, 1);
        let expected = 2.0 + (5.0 - 1.0 / 2f64.sqrt() - 2.0) / 3.0;
        assert!((c1.x - expected).abs() < 1e-12 && (c1.y - expected).abs() < 1e-12);
    }

    #[test]
    fn schedule_disperse_gather_disperse() {
        let crowd = Crowd::generate(&layout()).with_motion(Motion::default());
        let shown: Vec<usize> = (0..=100)
            .step_by(10)
            .map(|t| crowd.snapshot_at(t))
            .collect();
        assert_eq!(shown, vec![0, 1, 2, 3, 3, 3, 3, 2, 1, 0, 0]);
        let mut at0 = Vec::new();
        let mut at35 = Vec::new();
        crowd.positions_at(0, &mut at0);
        crowd.positions_at(35, &mut at35);
        // The first user belongs to spot (2, 2): it moved by the centre's shift.
        let shift = spot_centre(Point::new(2.0, 2.0), &Motion::default(), 3);
        assert!((at35[0].x - at0[0].x - (shift.x - 2.0)).abs() < 1e-12);
        // The last user is uniform: it stayed.
        assert_eq!(at35[99], at0[99]);
    }
}
