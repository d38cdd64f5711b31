//! Properties of the served count that hold for any placement (proptest).

use proptest::prelude::*;
use uavreg::model::{AccessModel, Evaluator, Params, Point};

fn point(lo: f64, hi: f64) -> impl Strategy<Value = Point> {
    (lo..hi, lo..hi).prop_map(|(x, y)| Point::new(x, y))
}

fn served(uavs: &[Point], users: &[Point]) -> usize {
    let access = AccessModel::new(&Params::default());
    Evaluator::new().served(&access, uavs, users)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// n ≤ N_u and n ≤ 25 × serving UAVs (each served user takes ≥ 1 RB).
    #[test]
    fn served_is_bounded(
        uavs in prop::collection::vec(point(0.0, 10.0), 0..8),
        users in prop::collection::vec(point(0.0, 10.0), 0..150),
    ) {
        let n = served(&uavs, &users);
        prop_assert!(n <= users.len());
        prop_assert!(n <= 25 * uavs.len());
    }

    /// A UAV whose disk holds no user changes nothing (it cannot interfere:
    /// nothing outside a disk hears its UAV).
    #[test]
    fn a_far_uav_changes_nothing(
        uavs in prop::collection::vec(point(0.0, 5.0), 1..7),
        users in prop::collection::vec(point(0.0, 5.0), 1..120),
        far in point(8.0, 10.0),
    ) {
        let mut more = uavs.clone();
        more.push(far);
        prop_assert_eq!(served(&uavs, &users), served(&more, &users));
    }

    /// The served count does not depend on the order the UAVs are listed in
    /// (random real positions: no exact distance ties).
    #[test]
    fn uav_order_does_not_matter(
        uavs in prop::collection::vec(point(0.0, 10.0), 1..8),
        users in prop::collection::vec(point(0.0, 10.0), 1..150),
        seed in any::<u64>(),
    ) {
        let mut shuffled = uavs.clone();
        // A seeded Fisher–Yates shuffle.
        let mut s = seed | 1;
        for i in (1..shuffled.len()).rev() {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            shuffled.swap(i, (s % (i as u64 + 1)) as usize);
        }
        prop_assert_eq!(served(&uavs, &users), served(&shuffled, &users));
    }

    /// The fast path (no UAV over capacity) and the greedy pass agree: the
    /// association serves exactly the count, and no UAV gives out more than
    /// its 25 RBs.
    #[test]
    fn association_respects_capacity(
        uavs in prop::collection::vec(point(3.0, 7.0), 1..6),
        users in prop::collection::vec(point(2.0, 8.0), 1..200),
    ) {
        let access = AccessModel::new(&Params::default());
        let mut assoc = Vec::new();
        let n = Evaluator::new().associate(&access, &uavs, &users, &mut assoc);
        prop_assert_eq!(n, assoc.iter().filter(|a| a.is_some()).count());
        let mut per_uav = vec![0usize; uavs.len()];
        for a in assoc.iter().flatten() {
            per_uav[*a] += 1;
        }
        prop_assert!(per_uav.iter().all(|&k| k <= 25));
    }
}
