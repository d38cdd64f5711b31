//! A parsed scenario file → the environment it defines, each part checked
//! against the model's ranges: the UAVs, the users (listed, read from CSV or
//! drawn, and their motion) and the state layout. The `[train]` table is
//! kept as data: the trainer checks it.

use std::path::Path;

use super::error::FieldError;
use super::file::{ScenarioFile, UavSection, UsersSection};
use crate::env::{Block, EnvConfig, StateLayout, UavInit};
use crate::model::Point;
use crate::model::access::MAX_UAVS;
use crate::model::params::Params;
use crate::model::users::{Crowd, CrowdLayout, Motion};

/// The most users a scenario may have.
pub const MAX_USERS: usize = 10_000;

/// Snapshots of the moving hot spots (the paper's four).
const SNAPSHOTS: usize = 4;

/// The environment `file` defines; `path` anchors a relative `users.csv`.
pub(super) fn build(file: &ScenarioFile, path: &Path) -> Result<EnvConfig, FieldError> {
    if file.name.trim().is_empty() {
        return Err(FieldError::new("name", "must not be empty"));
    }
    let p = &file.params;
    p.validate()
        .map_err(|e| FieldError::new(format!("params.{}", e.field), e.reason))?;
    let uavs = uavs(&file.uavs, p)?;
    let crowd = crowd(&file.users, p.area_side, path)?;
    Ok(EnvConfig {
        name: file.name.clone(),
        params: p.clone(),
        crowd,
        layout: layout(file, &uavs),
        uavs,
    })
}

fn check_inside(field: String, p: [f64; 2], side: f64) -> Result<Point, FieldError> {
    let pt = Point::new(p[0], p[1]);
    if !pt.is_finite() || !pt.inside_square(side) {
        return Err(FieldError::new(
            field,
            format!("outside the area [0, {side}]² (got ({}, {}))", p[0], p[1]),
        ));
    }
    Ok(pt)
}

/// The `[[uavs]]` entries: inside the area, a battery in (0, E_cap], a
/// launch before the horizon, a serving UAV above E_Thre.
fn uavs(list: &[UavSection], p: &Params) -> Result<Vec<UavInit>, FieldError> {
    if list.is_empty() || list.len() > MAX_UAVS {
        return Err(FieldError::new(
            "uavs",
            format!("a scenario has 1 to {MAX_UAVS} UAVs (got {})", list.len()),
        ));
    }
    list.iter()
        .enumerate()
        .map(|(i, u)| {
            let pos = check_inside(format!("uavs[{i}]"), [u.x, u.y], p.area_side)?;
            let energy = u.energy.unwrap_or(p.e_cap);
            if !(energy.is_finite() && energy > 0.0 && energy <= p.e_cap) {
                return Err(FieldError::new(
                    format!("uavs[{i}].energy"),
                    format!("must be in (0, E_cap = {}] (got {energy})", p.e_cap),
                ));
            }
            match u.launch {
                Some(t) if t >= p.horizon => Err(FieldError::new(
                    format!("uavs[{i}].launch"),
                    format!("epoch {t} is past the horizon N_T = {}", p.horizon),
                )),
                None if energy <= p.e_thre => Err(FieldError::new(
                    format!("uavs[{i}].energy"),
                    format!(
                        "a serving UAV must start above E_Thre = {} (got {energy})",
                        p.e_thre
                    ),
                )),
                _ => Ok(UavInit {
                    pos,
                    energy,
                    launch: u.launch,
                }),
            }
        })
        .collect()
}

/// The users: an explicit list, a CSV file or a draw around hot spots
/// (moving or not); 1 to [`MAX_USERS`] of them.
fn crowd(us: &UsersSection, side: f64, path: &Path) -> Result<Crowd, FieldError> {
    let crowd = match explicit_users(us, side, path)? {
        Some(_) if us.dynamic => {
            return Err(FieldError::new(
                "users.dynamic",
                "moving hot spots need drawn users, not an explicit list",
            ));
        }
        Some(pts) => Crowd::fixed(pts),
        None => drawn_crowd(us, side)?,
    };
    if crowd.is_empty() || crowd.len() > MAX_USERS {
        return Err(too_many_users(crowd.len()));
    }
    Ok(crowd)
}

fn too_many_users(n: usize) -> FieldError {
    FieldError::new(
        "users",
        format!("a scenario has 1 to {MAX_USERS} users (got {n})"),
    )
}

/// `users.points` or `users.csv`, when given (not both).
fn explicit_users(
    us: &UsersSection,
    side: f64,
    path: &Path,
) -> Result<Option<Vec<Point>>, FieldError> {
    match (&us.points, &us.csv) {
        (Some(_), Some(_)) => Err(FieldError::new(
            "users",
            "give either `points` or `csv`, not both",
        )),
        (Some(pts), None) => pts
            .iter()
            .enumerate()
            .map(|(i, q)| check_inside(format!("users.points[{i}]"), *q, side))
            .collect::<Result<Vec<_>, _>>()
            .map(Some),
        (None, Some(csv)) => {
            let csv_path = path.parent().unwrap_or(Path::new(".")).join(csv);
            let pts = crate::points::read_points(&csv_path)
                .map_err(|e| FieldError::new("users.csv", format!("{e:#}")))?;
            for (i, q) in pts.iter().enumerate() {
                check_inside(format!("users.csv row {}", i + 1), [q.x, q.y], side)?;
            }
            Ok(Some(pts))
        }
        (None, None) => Ok(None),
    }
}

/// Users drawn around the hot spots, and their motion when they move. The
/// count is checked before anything is drawn, and σ is at most the area's
/// side, so that the draw (by rejection, inside the area) ends.
fn drawn_crowd(us: &UsersSection, side: f64) -> Result<Crowd, FieldError> {
    if !(us.sigma.is_finite() && us.sigma > 0.0) {
        return Err(FieldError::new(
            "users.sigma",
            format!("must be > 0 (got {})", us.sigma),
        ));
    }
    if us.sigma > side {
        return Err(FieldError::new(
            "users.sigma",
            format!("must be at most the area's side {side} (got {})", us.sigma),
        ));
    }
    if us.centres.len() != us.spot_counts.len() {
        return Err(FieldError::new(
            "users.spot_counts",
            format!(
                "needs one count per centre ({} centres, {} counts)",
                us.centres.len(),
                us.spot_counts.len()
            ),
        ));
    }
    let count = us
        .spot_counts
        .iter()
        .try_fold(us.uniform, |a, &c| a.checked_add(c))
        .unwrap_or(usize::MAX);
    if count == 0 || count > MAX_USERS {
        return Err(too_many_users(count));
    }
    let centres = us
        .centres
        .iter()
        .enumerate()
        .map(|(i, c)| check_inside(format!("users.centres[{i}]"), *c, side))
        .collect::<Result<Vec<_>, _>>()?;
    let crowd = Crowd::generate(&CrowdLayout {
        area_side: side,
        centres,
        spot_counts: us.spot_counts.clone(),
        sigma: us.sigma,
        uniform: us.uniform,
        seed: us.seed,
    });
    Ok(if us.dynamic {
        crowd.with_motion(motion(us, side)?)
    } else {
        crowd
    })
}

/// The hot spots' motion: gather towards the centre, one snapshot per
/// segment of the schedule.
fn motion(us: &UsersSection, side: f64) -> Result<Motion, FieldError> {
    if !(us.gather_distance.is_finite() && us.gather_distance >= 0.0) {
        return Err(FieldError::new(
            "users.gather_distance",
            format!("must be >= 0 (got {})", us.gather_distance),
        ));
    }
    if us.segment_epochs == 0 {
        return Err(FieldError::new("users.segment_epochs", "must be >= 1"));
    }
    if us.schedule.is_empty() {
        return Err(FieldError::new("users.schedule", "must not be empty"));
    }
    if let Some(bad) = us.schedule.iter().find(|&&s| s == 0 || s > SNAPSHOTS) {
        return Err(FieldError::new(
            "users.schedule",
            format!("snapshots are 1..={SNAPSHOTS} (got {bad})"),
        ));
    }
    Ok(Motion {
        gather_point: Point::new(side / 2.0, side / 2.0),
        gather_distance: us.gather_distance,
        snapshots: SNAPSHOTS,
        schedule: us.schedule.clone(),
        segment_epochs: us.segment_epochs,
    })
}

/// The state layout: the file's, or altitude when a UAV launches during the
/// episode (else energy), with the epoch when the users move.
fn layout(file: &ScenarioFile, uavs: &[UavInit]) -> StateLayout {
    let any_launch = uavs.iter().any(|u| u.launch.is_some());
    StateLayout {
        block: file.layout.unwrap_or(if any_launch {
            Block::Altitude
        } else {
            Block::Energy
        }),
        time: file.time_in_state.unwrap_or(file.users.dynamic),
    }
}
