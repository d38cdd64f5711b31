//! Ground users: hot spots around moving centres plus uniform users
//! (docs/model.md; paper, section "Dynamic User Distribution").

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use serde::{Deserialize, Serialize};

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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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

/// What a ground station may know of a family's moving hot spots
/// (docs/model.md, "Residual policies"): the spots' start centres, how many
/// users each holds and how they move. These stay the scenario's on every
/// day of its family; only the users' offsets change. The users of a
/// [`Crowd`] that has it are listed spot by spot, the uniform users last,
/// and a forecast reads user i's spot from its place in that list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpotMotion {
    /// Hot-spot centres at snapshot 1.
    pub starts: Vec<Point>,
    /// Users per hot spot, in the order of `starts`.
    pub spot_counts: Vec<usize>,
    /// How the spots move.
    pub motion: Motion,
}

impl SpotMotion {
    /// The crowd as a ground station can forecast it at `epoch` from the
    /// users `now`: each hot-spot user keeps its offset from its spot's
    /// centre at `epoch`, the others stay put. With fewer users than the
    /// spots hold, or a malformed motion, nothing can be forecast: the
    /// users stand still.
    pub fn crowd_seen(&self, now: &[Point], epoch: u32) -> Crowd {
        let spot_users: usize = self.spot_counts.iter().sum();
        let m = &self.motion;
        let usable = self.starts.len() == self.spot_counts.len()
            && m.snapshots >= 1
            && m.segment_epochs >= 1
            && m.schedule.iter().all(|&k| (1..=m.snapshots).contains(&k));
        if !usable || now.len() < spot_users {
            return Crowd::fixed(now.to_vec());
        }
        let spot: Vec<Option<usize>> = self
            .spot_counts
            .iter()
            .enumerate()
            .flat_map(|(s, &c)| std::iter::repeat_n(Some(s), c))
            .chain(std::iter::repeat_n(None, now.len() - spot_users))
            .collect();
        let traces: Vec<Vec<Point>> = self
            .starts
            .iter()
            .map(|&c| (0..m.snapshots).map(|k| spot_centre(c, m, k)).collect())
            .collect();
        let mut crowd = Crowd {
            base: Vec::new(),
            spot,
            traces,
            motion: Some(m.clone()),
        };
        let k = crowd.snapshot_at(epoch);
        crowd.base = now
            .iter()
            .zip(&crowd.spot)
            .map(|(p, s)| match s {
                None => *p,
                Some(s) => {
                    let t = &crowd.traces[*s];
                    Point::new(p.x - t[k].x + t[0].x, p.y - t[k].y + t[0].y)
                }
            })
            .collect();
        crowd
    }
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

    /// The hot spots' motion as a ground station may know it (see
    /// [`SpotMotion`]), for a crowd whose spots move and whose users are
    /// listed spot by spot; `None` otherwise.
    pub fn spot_motion(&self) -> Option<SpotMotion> {
        let motion = self.motion.clone()?;
        let mut spot_counts = vec![0; self.traces.len()];
        let mut last = 0;
        for s in &self.spot {
            match s {
                Some(s) if *s >= last => {
                    last = *s;
                    spot_counts[*s] += 1;
                }
                Some(_) => return None,
                None => last = usize::MAX,
            }
        }
        if spot_counts.iter().sum::<usize>() == 0 {
            return None;
        }
        Some(SpotMotion {
            starts: self.traces.iter().map(|t| t[0]).collect(),
            spot_counts,
            motion,
        })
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

    #[test]
    fn a_forecast_from_the_users_now_is_the_crowd() {
        let crowd = Crowd::generate(&layout()).with_motion(Motion::default());
        let spots = crowd.spot_motion().expect("moving spots");
        assert_eq!(spots.spot_counts, vec![18, 17, 18, 17]);
        let (mut now, mut later, mut seen) = (Vec::new(), Vec::new(), Vec::new());
        for t in [0, 9, 35, 69, 99] {
            crowd.positions_at(t, &mut now);
            let forecast = spots.crowd_seen(&now, t);
            for e in t..=100 {
                crowd.positions_at(e, &mut later);
                forecast.positions_at(e, &mut seen);
                for (a, b) in later.iter().zip(&seen) {
                    assert!(a.dist(*b) < 1e-9, "epoch {t} -> {e}");
                }
            }
        }
        // Too few users to tell the spots: they stand still.
        let few = spots.crowd_seen(&now[..10], 9);
        assert!(!few.is_dynamic());
        assert!(Crowd::generate(&layout()).spot_motion().is_none());
    }
}
