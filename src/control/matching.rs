//! Least-total-distance assignment of target positions to UAVs.

use pathfinding::prelude::{Matrix, kuhn_munkres_min};

use crate::model::Point;

/// Resolution of the distances handed to the Hungarian method, units.
const RESOLUTION: f64 = 1e-9;

/// For UAVs at `from` and as many `targets`, the target index of each UAV
/// such that the total horizontal distance is least (Hungarian method).
pub fn assign(from: &[Point], targets: &[Point]) -> Vec<usize> {
    assert_eq!(from.len(), targets.len(), "one target per UAV");
    if from.is_empty() {
        return Vec::new();
    }
    let rows: Vec<Vec<i64>> = from
        .iter()
        .map(|a| {
            targets
                .iter()
                .map(|b| (a.dist(*b) / RESOLUTION).round() as i64)
                .collect()
        })
        .collect();
    let m = Matrix::from_rows(rows).expect("square matrix");
    kuhn_munkres_min(&m).1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_pairs_are_uncrossed() {
        let from = [Point::new(0.0, 0.0), Point::new(10.0, 0.0)];
        let targets = [Point::new(9.0, 0.0), Point::new(1.0, 0.0)];
        assert_eq!(assign(&from, &targets), vec![1, 0]);
    }
}
