//! Families of days (docs/model.md, "Families of days, and held-out
//! evaluation"): a scenario file plus a seed gives one day. The users are
//! redrawn around the same hot spots, the starts move, the low battery goes
//! to another serving UAV and the joiner launches at another epoch. Seed 0
//! is the file as written.
//!
//! A draw works on the file as written ([`ScenarioFile`]) and gives another
//! file, so that the drawn day is checked and built exactly as a file is.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::Kind;
use super::file::ScenarioFile;

/// Half-width (units) of the square each serving UAV's start moves in.
pub const START_JITTER: f64 = 1.0;
/// E_0 range (unit·s) of the drawn low battery (quits at about epoch 10..45).
pub const QUIT_ENERGY: (f64, f64) = (250.0, 600.0);
/// E_0 range of chain-n5's second quitter.
pub const SECOND_QUIT_ENERGY: (f64, f64) = (700.0, 1100.0);
/// Launch-epoch range of the joiner.
pub const LAUNCH: (u32, u32) = (5, 30);
/// Launch-epoch range of a chain's joiner.
pub const CHAIN_LAUNCH: (u32, u32) = (35, 55);

/// What a draw changes of a file: what kind of day it is, read from the
/// file itself (which UAVs start low, which launch) and from `kind`, the
/// scenario table's kind when the file is one of the shipped ones.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyShape {
    /// UAVs (indices) that start low, lowest battery first: the quitters.
    pub quitters: Vec<usize>,
    /// UAVs that launch during the episode.
    pub joiners: Vec<usize>,
    /// Whether the users are drawn (not listed or read from CSV).
    pub users_drawn: bool,
    /// Whether the launch range is a chain's.
    pub chain: bool,
}

impl FamilyShape {
    /// The shape of `file`; `kind` is its row of the scenario table, if any.
    pub fn of(file: &ScenarioFile, kind: Option<Kind>) -> Self {
        let cap = file.params.e_cap;
        let mut quitters: Vec<usize> = (0..file.uavs.len())
            .filter(|&i| {
                let u = &file.uavs[i];
                u.launch.is_none() && u.energy.is_some_and(|e| e < cap)
            })
            .collect();
        quitters.sort_by(|&a, &b| {
            let e = |i: usize| file.uavs[i].energy.unwrap_or(cap);
            e(a).total_cmp(&e(b))
        });
        let joiners = (0..file.uavs.len())
            .filter(|&i| file.uavs[i].launch.is_some())
            .collect();
        Self {
            quitters,
            joiners,
            users_drawn: file.users.points.is_none() && file.users.csv.is_none(),
            chain: kind == Some(Kind::Chain),
        }
    }
}

/// The day of `file`'s family drawn from `seed` (0: the file as written).
/// `kind` is the file's row of the scenario table, if any (a chain draws
/// its joiner's launch later).
pub fn draw(file: &ScenarioFile, kind: Option<Kind>, seed: u64) -> ScenarioFile {
    if seed == 0 {
        return file.clone();
    }
    let shape = FamilyShape::of(file, kind);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = file.clone();
    let side = file.params.area_side;
    // Users: a new seed of the same layout.
    let user_seed: u64 = rng.random();
    if shape.users_drawn {
        out.users.seed = user_seed;
    }
    // Starts: every UAV that serves at epoch 0 moves within ±START_JITTER.
    for u in out.uavs.iter_mut().filter(|u| u.launch.is_none()) {
        let dx = rng.random_range(-START_JITTER..=START_JITTER);
        let dy = rng.random_range(-START_JITTER..=START_JITTER);
        u.x = (u.x + dx).clamp(0.0, side);
        u.y = (u.y + dy).clamp(0.0, side);
    }
    // Quits: the low batteries go to serving UAVs drawn without repeats.
    if !shape.quitters.is_empty() {
        let mut serving: Vec<usize> = (0..out.uavs.len())
            .filter(|&i| out.uavs[i].launch.is_none())
            .collect();
        for &i in &serving {
            out.uavs[i].energy = None;
        }
        for (k, _) in shape.quitters.iter().enumerate() {
            if serving.is_empty() {
                break;
            }
            let pick = serving.remove(rng.random_range(0..serving.len()));
            let (lo, hi) = if k == 0 {
                QUIT_ENERGY
            } else {
                SECOND_QUIT_ENERGY
            };
            out.uavs[pick].energy = Some(rng.random_range(lo..=hi));
        }
    }
    // Joins: a new launch epoch, the waiting place as written.
    let (lo, hi) = if shape.chain { CHAIN_LAUNCH } else { LAUNCH };
    let last = file.params.horizon.saturating_sub(1);
    for &j in &shape.joiners {
        out.uavs[j].launch = Some(rng.random_range(lo..=hi).min(last));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::file;

    fn quit_file() -> ScenarioFile {
        let text = "name = \"q\"\n\
            [[uavs]]\nx = 2.0\ny = 2.0\nenergy = 350\n\
            [[uavs]]\nx = 8.0\ny = 8.0\n\
            [[uavs]]\nx = 2.0\ny = 8.0\n\
            [[uavs]]\nx = 5.0\ny = 5.0\nlaunch = 11\n";
        file::parse(text, "q.toml").unwrap()
    }

    #[test]
    fn seed_zero_is_the_file() {
        let f = quit_file();
        assert_eq!(draw(&f, None, 0), f);
    }

    #[test]
    fn draws_are_deterministic_and_differ() {
        let f = quit_file();
        assert_eq!(draw(&f, None, 7), draw(&f, None, 7));
        assert_ne!(draw(&f, None, 7), draw(&f, None, 8));
    }

    #[test]
    fn a_draw_keeps_the_family_rules() {
        let f = quit_file();
        let mut low_on = [0usize; 3];
        for seed in 1..200 {
            let d = draw(&f, None, seed);
            assert_ne!(d.users.seed, f.users.seed);
            let lows: Vec<usize> = (0..3).filter(|&i| d.uavs[i].energy.is_some()).collect();
            assert_eq!(lows.len(), 1, "one low battery");
            let e = d.uavs[lows[0]].energy.unwrap();
            assert!((QUIT_ENERGY.0..=QUIT_ENERGY.1).contains(&e));
            low_on[lows[0]] += 1;
            for (a, b) in d.uavs.iter().zip(&f.uavs).take(3) {
                assert!((a.x - b.x).abs() <= START_JITTER && (a.y - b.y).abs() <= START_JITTER);
                assert!((0.0..=10.0).contains(&a.x) && (0.0..=10.0).contains(&a.y));
            }
            // The joiner waits where it was written, launching in range.
            assert_eq!((d.uavs[3].x, d.uavs[3].y), (5.0, 5.0));
            let l = d.uavs[3].launch.unwrap();
            assert!((LAUNCH.0..=LAUNCH.1).contains(&l));
        }
        assert!(low_on.iter().all(|&c| c > 30), "{low_on:?}");
    }

    #[test]
    fn a_chain_draws_two_quitters_and_a_late_joiner() {
        let text = "name = \"c\"\n\
            [[uavs]]\nx = 2.0\ny = 2.0\nenergy = 350\n\
            [[uavs]]\nx = 8.0\ny = 8.0\nenergy = 900\n\
            [[uavs]]\nx = 2.0\ny = 8.0\n\
            [[uavs]]\nx = 5.0\ny = 5.0\nlaunch = 41\n";
        let f = file::parse(text, "c.toml").unwrap();
        let shape = FamilyShape::of(&f, Some(Kind::Chain));
        assert_eq!(shape.quitters, vec![0, 1]);
        for seed in 1..50 {
            let d = draw(&f, Some(Kind::Chain), seed);
            let mut e: Vec<f64> = d.uavs[..3].iter().filter_map(|u| u.energy).collect();
            e.sort_by(f64::total_cmp);
            assert_eq!(e.len(), 2);
            assert!(e[0] <= QUIT_ENERGY.1 && e[1] >= SECOND_QUIT_ENERGY.0);
            let l = d.uavs[3].launch.unwrap();
            assert!((CHAIN_LAUNCH.0..=CHAIN_LAUNCH.1).contains(&l));
        }
    }

    #[test]
    fn listed_users_are_kept() {
        let text = "name = \"s\"\n[users]\npoints = [[1.0, 1.0]]\n[[uavs]]\nx = 2.0\ny = 2.0\n";
        let f = file::parse(text, "s.toml").unwrap();
        let d = draw(&f, Some(Kind::Static), 3);
        assert_eq!(d.users, f.users);
        assert_ne!(d.uavs[0].x, f.uavs[0].x);
    }
}
