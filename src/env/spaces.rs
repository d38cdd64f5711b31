//! The state and action spaces, written once (docs/model.md): the state
//! layouts and their encoding, the two action decodings
//! and the action space that turns an actor output into moves. The
//! environment, the controllers, the trainer and ground_control all use these.

use serde::{Deserialize, Serialize};

use super::uav::Uav;
use crate::model::Point;
use crate::model::users::SpotMotion;

/// The third block of the state vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Block {
    /// Battery residuals E_1..E_N (quit-type and static scenarios).
    Energy,
    /// Altitudes H_1..H_N (join-type scenarios).
    Altitude,
}

/// A state layout: [x_1..x_N, y_1..y_N, block_1..block_N] and, with `time`,
/// the epoch t appended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct StateLayout {
    /// The third block.
    pub block: Block,
    /// Whether the epoch is appended (dynamic-user scenarios).
    pub time: bool,
}

impl StateLayout {
    /// State dimension for `n` UAVs: 3N, or 3N + 1 with time.
    pub fn dim(&self, n: usize) -> usize {
        3 * n + usize::from(self.time)
    }

    /// A short name, e.g. "xy-energy" or "xy-altitude-t".
    pub fn name(&self) -> String {
        let b = match self.block {
            Block::Energy => "energy",
            Block::Altitude => "altitude",
        };
        if self.time {
            format!("xy-{b}-t")
        } else {
            format!("xy-{b}")
        }
    }

    /// Writes the raw (not normalised) state of `uavs` at `epoch` into `out`.
    pub fn encode(&self, uavs: &[Uav], epoch: u32, out: &mut Vec<f64>) {
        self.encode_with(
            uavs.len(),
            |i| (uavs[i].pos, uavs[i].energy, uavs[i].altitude),
            epoch,
            out,
        );
    }

    /// Writes the raw state of `n` UAVs into `out`, UAV `i` read as
    /// `uav(i) = (position, battery residual, altitude)`: what a caller that
    /// holds readings rather than [`Uav`]s (ground_control) encodes with.
    pub fn encode_with(
        &self,
        n: usize,
        uav: impl Fn(usize) -> (Point, f64, f64),
        epoch: u32,
        out: &mut Vec<f64>,
    ) {
        out.clear();
        out.extend((0..n).map(|i| uav(i).0.x));
        out.extend((0..n).map(|i| uav(i).0.y));
        match self.block {
            Block::Energy => out.extend((0..n).map(|i| uav(i).1)),
            Block::Altitude => out.extend((0..n).map(|i| uav(i).2)),
        }
        if self.time {
            out.push(f64::from(epoch));
        }
    }
}

/// One UAV's command for a slot: fly `distance` units in `direction`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Move {
    /// α, radians counter-clockwise from +x (east).
    pub direction: f64,
    /// d, units, in [0, d_max]; 0 hovers.
    pub distance: f64,
}

impl Move {
    /// Stay in place for the slot.
    pub const HOVER: Move = Move {
        direction: 0.0,
        distance: 0.0,
    };

    /// The move, made safe: a non-finite value hovers, the distance is clamped
    /// to [0, d_max] and the direction wrapped to [0, 2π).
    pub fn sanitized(self, d_max: f64) -> Move {
        if !self.direction.is_finite() || !self.distance.is_finite() {
            return Move::HOVER;
        }
        Move {
            direction: self.direction.rem_euclid(std::f64::consts::TAU),
            distance: self.distance.clamp(0.0, d_max),
        }
    }
}

/// `m` shortened so that a UAV at `from` stays inside [0, side]²: the
/// direction is kept and the distance cut to where the straight flight meets
/// the edge (docs/ros.md: "a command that would leave the area is shortened").
pub fn shorten_to_area(from: Point, m: Move, side: f64) -> Move {
    if m.distance <= 0.0 {
        return m;
    }
    let (s, c) = m.direction.sin_cos();
    let mut t = m.distance;
    for (p, v) in [(from.x, c), (from.y, s)] {
        if v > 1e-15 {
            t = t.min((side - p) / v);
        } else if v < -1e-15 {
            t = t.min((0.0 - p) / v);
        }
    }
    Move {
        direction: m.direction,
        distance: t.max(0.0),
    }
}

/// What a decoded move that would leave the area becomes (docs/model.md, step 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EdgeRule {
    /// Shortened to stop at the edge (the policy never ends an episode).
    Shorten,
    /// Passed on as is: the environment cancels it and terminates (paper).
    Terminate,
}

/// How an actor output a ∈ [−1, 1]^{2N} becomes one move per UAV. Both
/// decodings reach the same moves (any direction, 0..d_max).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActionDecoding {
    /// The paper's: a = [a_α, a_d], α_i = π·(a_i + 1),
    /// d_i = d_max·(a_{N+i} + 1)/2. Hovering needs a saturated tanh and east
    /// is where α wraps. Policy files without the field are polar.
    #[default]
    Polar,
    /// u_i = (a_i, a_{N+i}), scaled to the unit disk when |u_i| > 1;
    /// α_i = atan2(u_i,y, u_i,x) mod 2π, d_i = d_max·|u_i|. Hovering is
    /// u_i = 0 and no direction wraps.
    Cartesian,
}

impl ActionDecoding {
    /// The decoding's name as policy files write it.
    pub fn name(self) -> &'static str {
        match self {
            ActionDecoding::Polar => "polar",
            ActionDecoding::Cartesian => "cartesian",
        }
    }

    /// Decodes `action` (2N values; each clamped to [−1, 1] first; a NaN
    /// hovers) into N moves of at most `d_max`.
    pub fn decode(self, action: &[f64], d_max: f64) -> Vec<Move> {
        let n = action.len() / 2;
        let clamp = |v: f64| {
            if v.is_nan() {
                f64::NAN
            } else {
                v.clamp(-1.0, 1.0)
            }
        };
        (0..n)
            .map(|i| {
                let (a, b) = (clamp(action[i]), clamp(action[n + i]));
                let m = match self {
                    ActionDecoding::Polar => Move {
                        direction: std::f64::consts::PI * (a + 1.0),
                        distance: d_max * (b + 1.0) / 2.0,
                    },
                    ActionDecoding::Cartesian => {
                        let r = a.hypot(b);
                        if r == 0.0 {
                            Move::HOVER
                        } else {
                            Move {
                                direction: b.atan2(a).rem_euclid(std::f64::consts::TAU),
                                distance: d_max * r.min(1.0),
                            }
                        }
                    }
                };
                m.sanitized(d_max)
            })
            .collect()
    }

    /// The inverse of [`ActionDecoding::decode`] for moves in range: the actor
    /// output that decodes to `moves`.
    pub fn encode(self, moves: &[Move], d_max: f64) -> Vec<f64> {
        let n = moves.len();
        let mut a = vec![0.0; 2 * n];
        for (i, m) in moves.iter().enumerate() {
            let m = m.sanitized(d_max);
            match self {
                ActionDecoding::Polar => {
                    a[i] = m.direction / std::f64::consts::PI - 1.0;
                    a[n + i] = 2.0 * m.distance / d_max - 1.0;
                }
                ActionDecoding::Cartesian => {
                    let r = m.distance / d_max;
                    a[i] = r * m.direction.cos();
                    a[n + i] = r * m.direction.sin();
                }
            }
        }
        a
    }
}

/// The action space of a policy: its decoding, d_max and edge rule. The one
/// place where an actor output becomes the moves a controller sends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionSpace {
    /// How the actor's output is decoded.
    pub decoding: ActionDecoding,
    /// Longest move per slot, units.
    pub d_max: f64,
    /// What a move past the edge becomes.
    pub edge: EdgeRule,
}

impl ActionSpace {
    /// The moves for actor output `action` of UAVs now at `positions`, in an
    /// area of side `side`: decoded, then shortened at the edge under
    /// [`EdgeRule::Shorten`].
    pub fn moves(&self, action: &[f64], positions: &[Point], side: f64) -> Vec<Move> {
        let mut moves = self.decoding.decode(action, self.d_max);
        if self.edge == EdgeRule::Shorten {
            for (m, p) in moves.iter_mut().zip(positions) {
                *m = shorten_to_area(*p, *m, side);
            }
        }
        moves
    }
}

/// A residual policy (docs/model.md, "Residual policies"): the actor
/// corrects the moves of a base controller that a ground station can run,
/// and reads, beside the scenario's state, a view of the users.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Residual {
    /// The base controller: `planner:LEAD:observed` (sees the users now) or
    /// `planner:LEAD:forecast` (also forecasts them by `motion`).
    pub base: String,
    /// Longest correction, as a fraction of d_max (in (0, 2]).
    pub scale: f64,
    /// The family's hot-spot motion, which a `forecast` base needs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<SpotMotion>,
}

impl Residual {
    /// The base planner's lead: `planner:LEAD:observed` or
    /// `planner:LEAD:forecast` gives LEAD (1..=10); anything else is not a
    /// base, nor is a forecast without its motion.
    pub fn lead(&self) -> Option<u32> {
        let rest = self.base.strip_prefix("planner:")?;
        let lead = match rest.strip_suffix(":observed") {
            Some(l) => l,
            None if self.motion.is_some() => rest.strip_suffix(":forecast")?,
            None => return None,
        };
        let lead = lead.parse().ok()?;
        (1..=10).contains(&lead).then_some(lead)
    }

    /// Whether the base forecasts the users (`planner:LEAD:forecast`).
    pub fn forecasts(&self) -> bool {
        self.base.ends_with(":forecast")
    }

    /// Inputs the user view appends to the state for `n` UAVs: per UAV the
    /// base move's east and north components, then per UAV the users in its
    /// coverage disk.
    pub fn view_dim(n: usize) -> usize {
        3 * n
    }

    /// Appends the user view to `out`: the base moves `base` as vectors
    /// (units), then, for each UAV at `positions`, the users of `users`
    /// within `radius` of it times N / N_u (1 when the users spread evenly
    /// over the N disks).
    pub fn encode_view(
        base: &[Move],
        positions: &[Point],
        users: &[Point],
        radius: f64,
        out: &mut Vec<f64>,
    ) {
        out.extend(base.iter().map(|m| m.distance * m.direction.cos()));
        out.extend(base.iter().map(|m| m.distance * m.direction.sin()));
        let n = positions.len() as f64;
        let total = users.len().max(1) as f64;
        let r2 = radius * radius;
        out.extend(positions.iter().map(|p| {
            let near = users
                .iter()
                .filter(|u| (u.x - p.x).powi(2) + (u.y - p.y).powi(2) <= r2)
                .count();
            near as f64 * n / total
        }));
    }

    /// The moves: each base move as a vector plus the actor's correction
    /// `scale`·d_max·(a_i, a_{N+i}) (each a clamped to [−1, 1]; NaN: no
    /// correction), at most d_max long.
    pub fn correct(&self, base: &[Move], action: &[f64], d_max: f64) -> Vec<Move> {
        let n = base.len();
        let a = |k: usize| {
            let v = action.get(k).copied().unwrap_or(0.0);
            if v.is_finite() {
                v.clamp(-1.0, 1.0)
            } else {
                0.0
            }
        };
        let r = self.scale * d_max;
        base.iter()
            .enumerate()
            .map(|(i, m)| {
                let x = m.distance * m.direction.cos() + r * a(i);
                let y = m.distance * m.direction.sin() + r * a(n + i);
                let d = x.hypot(y);
                if d < 1e-12 {
                    Move::HOVER
                } else {
                    Move {
                        direction: y.atan2(x).rem_euclid(std::f64::consts::TAU),
                        distance: d.min(d_max),
                    }
                    .sanitized(d_max)
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zero_residual_is_the_base() {
        let r = Residual {
            base: "planner:1:observed".into(),
            scale: 0.5,
            motion: None,
        };
        let base = vec![
            Move {
                direction: 1.0,
                distance: 0.7,
            },
            Move::HOVER,
        ];
        let m = r.correct(&base, &[0.0; 4], 1.0);
        assert!((m[0].direction - 1.0).abs() < 1e-12 && (m[0].distance - 0.7).abs() < 1e-12);
        assert_eq!(m[1], Move::HOVER);
        // A full correction east on a hovering UAV: scale·d_max east; past
        // d_max it is cut.
        let m = r.correct(&base, &[0.0, 1.0, 0.0, 0.0], 1.0);
        assert!((m[1].distance - 0.5).abs() < 1e-12 && m[1].direction.abs() < 1e-12);
        let m = r.correct(
            &[Move {
                direction: 0.0,
                distance: 1.0,
            }],
            &[1.0, 0.0],
            1.0,
        );
        assert_eq!(m[0].distance, 1.0);
        let m = r.correct(&base, &[f64::NAN, 0.0, 0.0, 0.0], 1.0);
        assert!((m[0].distance - 0.7).abs() < 1e-12);
    }

    #[test]
    fn the_user_view_counts_users_in_each_disk() {
        let mut out = Vec::new();
        let users = [
            Point::new(0.0, 0.0),
            Point::new(0.5, 0.0),
            Point::new(5.0, 5.0),
            Point::new(9.0, 9.0),
        ];
        let at = [Point::new(0.0, 0.0), Point::new(5.0, 5.0)];
        let base = [
            Move {
                direction: std::f64::consts::FRAC_PI_2,
                distance: 1.0,
            },
            Move::HOVER,
        ];
        Residual::encode_view(&base, &at, &users, 1.0, &mut out);
        assert_eq!(out.len(), Residual::view_dim(2));
        assert!(out[0].abs() < 1e-12 && (out[2] - 1.0).abs() < 1e-12);
        // 2 and 1 of 4 users, times N / N_u = 2 / 4.
        assert_eq!(&out[4..], &[1.0, 0.5]);
    }

    #[test]
    fn action_round_trip() {
        let moves = vec![
            Move {
                direction: 0.5,
                distance: 0.25,
            },
            Move {
                direction: 6.0,
                distance: 1.0,
            },
        ];
        for dec in [ActionDecoding::Polar, ActionDecoding::Cartesian] {
            let back = dec.decode(&dec.encode(&moves, 1.0), 1.0);
            for (a, b) in moves.iter().zip(&back) {
                assert!((a.direction - b.direction).abs() < 1e-12, "{dec:?}");
                assert!((a.distance - b.distance).abs() < 1e-12, "{dec:?}");
            }
        }
        let m = ActionDecoding::Polar.decode(&[-1.0, -1.0], 1.0);
        assert_eq!(m[0], Move::HOVER);
    }

    #[test]
    fn cartesian_hovers_at_zero() {
        let m = ActionDecoding::Cartesian.decode(&[0.0, 0.0, 0.0, 0.0], 1.0);
        assert_eq!(m, vec![Move::HOVER, Move::HOVER]);
        // The untrained polar actor (a = 0) flies west at d_max / 2 instead.
        let m = ActionDecoding::Polar.decode(&[0.0, 0.0], 1.0);
        assert!((m[0].direction - std::f64::consts::PI).abs() < 1e-12);
        assert!((m[0].distance - 0.5).abs() < 1e-12);
    }

    #[test]
    fn cartesian_does_not_wrap_across_east() {
        // Just north and just south of east: nearby outputs, nearby moves.
        let eps = 1e-6;
        let north = ActionDecoding::Cartesian.decode(&[0.8, eps], 1.0)[0];
        let south = ActionDecoding::Cartesian.decode(&[0.8, -eps], 1.0)[0];
        let (dn, ds) = (
            Point::new(0.0, 0.0).moved(north.direction, north.distance),
            Point::new(0.0, 0.0).moved(south.direction, south.distance),
        );
        assert!(dn.dist(ds) < 1e-5, "{dn:?} vs {ds:?}");
        assert!((north.distance - 0.8).abs() < 1e-9);
        // Polar: the same two neighbours in output space are a full turn apart
        // in a, at the bound.
        let a = ActionDecoding::Polar.encode(&[north, south], 1.0);
        assert!((a[0] - a[1]).abs() > 1.9, "{a:?}");
    }

    #[test]
    fn cartesian_scales_to_the_disk() {
        let m = ActionDecoding::Cartesian.decode(&[1.0, 1.0], 2.0)[0];
        assert!((m.distance - 2.0).abs() < 1e-12);
        assert!((m.direction - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        let m = ActionDecoding::Cartesian.decode(&[0.3, -0.4], 2.0)[0];
        assert!((m.distance - 1.0).abs() < 1e-12);
        let m = ActionDecoding::Cartesian.decode(&[5.0, 0.0], 1.0)[0];
        assert_eq!((m.direction, m.distance), (0.0, 1.0));
        let m = ActionDecoding::Cartesian.decode(&[f64::NAN, 0.0], 1.0)[0];
        assert_eq!(m, Move::HOVER);
    }

    #[test]
    fn space_shortens_at_the_edge_only_when_asked() {
        let a = ActionDecoding::Cartesian.encode(
            &[Move {
                direction: 0.0,
                distance: 1.0,
            }],
            1.0,
        );
        let at = [Point::new(9.5, 5.0)];
        let mut space = ActionSpace {
            decoding: ActionDecoding::Cartesian,
            d_max: 1.0,
            edge: EdgeRule::Shorten,
        };
        assert!((space.moves(&a, &at, 10.0)[0].distance - 0.5).abs() < 1e-12);
        space.edge = EdgeRule::Terminate;
        assert!((space.moves(&a, &at, 10.0)[0].distance - 1.0).abs() < 1e-12);
    }

    #[test]
    fn shortening_stops_at_the_edge() {
        use crate::model::Point;
        let m = shorten_to_area(
            Point::new(9.5, 5.0),
            Move {
                direction: 0.0,
                distance: 1.0,
            },
            10.0,
        );
        assert!((m.distance - 0.5).abs() < 1e-12);
        let diag = Move {
            direction: 5.0 * std::f64::consts::FRAC_PI_4,
            distance: 1.0,
        };
        let m = shorten_to_area(Point::new(0.2, 0.6), diag, 10.0);
        assert!((m.distance - 0.2 * 2f64.sqrt()).abs() < 1e-12);
        let inside = Move {
            direction: 1.0,
            distance: 0.7,
        };
        assert_eq!(shorten_to_area(Point::new(5.0, 5.0), inside, 10.0), inside);
        let at_edge = shorten_to_area(
            Point::new(10.0, 5.0),
            Move {
                direction: 0.0,
                distance: 1.0,
            },
            10.0,
        );
        assert_eq!(at_edge.distance, 0.0);
    }

    #[test]
    fn sanitize_hovers_on_nan() {
        let m = Move {
            direction: f64::NAN,
            distance: 1.0,
        }
        .sanitized(1.0);
        assert_eq!(m, Move::HOVER);
        let m = Move {
            direction: -1.0,
            distance: 5.0,
        }
        .sanitized(1.0);
        assert!((m.direction - (std::f64::consts::TAU - 1.0)).abs() < 1e-12);
        assert_eq!(m.distance, 1.0);
    }
}
