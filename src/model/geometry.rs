//! Plane geometry of the target area: points in *units* (1 unit = 100 m).

use serde::{Deserialize, Serialize};

/// A horizontal position in units; x points east, y north.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// East coordinate, units.
    pub x: f64,
    /// North coordinate, units.
    pub y: f64,
}

impl Point {
    /// A point from its coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Squared horizontal distance to `other`, units².
    #[inline]
    pub fn dist2(self, other: Point) -> f64 {
        let dx = self.x - other.x;
        let dy = self.y - other.y;
        dx * dx + dy * dy
    }

    /// Horizontal distance to `other`, units.
    #[inline]
    pub fn dist(self, other: Point) -> f64 {
        self.dist2(other).sqrt()
    }

    /// The point reached by flying `distance` units in direction `direction`
    /// (radians, counter-clockwise from +x).
    #[inline]
    pub fn moved(self, direction: f64, distance: f64) -> Point {
        let (s, c) = direction.sin_cos();
        Point::new(self.x + distance * c, self.y + distance * s)
    }

    /// Whether the point lies in the closed square [0, side]².
    #[inline]
    pub fn inside_square(self, side: f64) -> bool {
        (0.0..=side).contains(&self.x) && (0.0..=side).contains(&self.y)
    }

    /// Whether both coordinates are finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}
