//! The paper's state layouts and action decoding (paper, sections "State
//! Space" and "Action Definition"; MODEL.md, "State and action").

use serde::{Deserialize, Serialize};

use super::uav::Uav;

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
        out.clear();
        out.extend(uavs.iter().map(|u| u.pos.x));
        out.extend(uavs.iter().map(|u| u.pos.y));
        match self.block {
            Block::Energy => out.extend(uavs.iter().map(|u| u.energy)),
            Block::Altitude => out.extend(uavs.iter().map(|u| u.altitude)),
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
/// the edge (ROS.md: "a command that would leave the area is shortened").
pub fn shorten_to_area(from: crate::model::Point, m: Move, side: f64) -> Move {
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

/// Decodes an actor output a ∈ [−1, 1]^{2N} = [a_α, a_d]:
/// α_i = π·(a_i + 1), d_i = d_max·(a_{N+i} + 1)/2. Values outside [−1, 1]
/// are clamped first.
pub fn decode_action(action: &[f64], d_max: f64) -> Vec<Move> {
    let n = action.len() / 2;
    (0..n)
        .map(|i| {
            let a = action[i].clamp(-1.0, 1.0);
            let b = action[n + i].clamp(-1.0, 1.0);
            Move {
                direction: std::f64::consts::PI * (a + 1.0),
                distance: d_max * (b + 1.0) / 2.0,
            }
        })
        .collect()
}

/// The inverse of [`decode_action`] for moves in range: the actor output that
/// decodes to `moves`.
pub fn encode_action(moves: &[Move], d_max: f64) -> Vec<f64> {
    let n = moves.len();
    let mut a = vec![0.0; 2 * n];
    for (i, m) in moves.iter().enumerate() {
        let m = m.sanitized(d_max);
        a[i] = m.direction / std::f64::consts::PI - 1.0;
        a[n + i] = 2.0 * m.distance / d_max - 1.0;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let back = decode_action(&encode_action(&moves, 1.0), 1.0);
        for (a, b) in moves.iter().zip(&back) {
            assert!((a.direction - b.direction).abs() < 1e-12);
            assert!((a.distance - b.distance).abs() < 1e-12);
        }
        let m = decode_action(&[-1.0, -1.0], 1.0);
        assert_eq!(
            m[0],
            Move {
                direction: 0.0,
                distance: 0.0
            }
        );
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
