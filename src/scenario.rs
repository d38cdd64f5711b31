//! Scenario files (TOML) → environment configurations, with one-line errors
//! that name the file, the field and what is wrong.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::env::{Block, EnvConfig, StateLayout, UavInit};
use crate::model::Point;
use crate::model::access::MAX_UAVS;
use crate::model::params::Params;
use crate::model::users::{Crowd, CrowdLayout, Motion};

/// Hot-spot spread σ (units) calibrated so that the static optimum of the
/// default users for N = 3..6 lies within ±4 of the paper's 56/71/80/88
/// (README, "Calibration").
pub const DEFAULT_SIGMA: f64 = 1.1;

/// What happens to the lineup in a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// No lineup change; the users stand still.
    Static,
    /// One UAV quits (battery low).
    Quit,
    /// One UAV joins (launched, climbs, serves).
    Join,
    /// The users move (and the lineup may change too).
    Dynamic,
}

/// One scenario of MODEL.md's table: its name in `bringup/scenarios/`, its
/// kind and what the paper reports for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Entry {
    /// Name (`bringup/scenarios/NAME.toml`, `policies/NAME.toml`).
    pub name: &'static str,
    /// Kind.
    pub kind: Kind,
    /// The paper's claim for it, in words.
    pub paper: &'static str,
}

const fn entry(name: &'static str, kind: Kind, paper: &'static str) -> Entry {
    Entry { name, kind, paper }
}

/// The 14 scenarios of MODEL.md's table.
pub const TABLE: [Entry; 14] = [
    entry("static-n3", Kind::Static, "56 served"),
    entry("static-n4", Kind::Static, "71 served"),
    entry("static-n5", Kind::Static, "80 served"),
    entry("static-n6", Kind::Static, "88 served"),
    entry("quit-n4", Kind::Quit, "marginal gain"),
    entry("quit-n5", Kind::Quit, "gain up to +20%"),
    entry("quit-n6", Kind::Quit, "gain up to +20%"),
    entry("join-n3", Kind::Join, "gain ≥ +10%"),
    entry("join-n4", Kind::Join, "gain ≥ +10%"),
    entry("join-n5", Kind::Join, "gain ≥ +10%"),
    entry("dyn-n4", Kind::Dynamic, "follows the hot spots"),
    entry("dyn-n5", Kind::Dynamic, "follows the hot spots"),
    entry(
        "dyn-quit-n5",
        Kind::Dynamic,
        "follows the hot spots through a quit",
    ),
    entry(
        "dyn-join-n4",
        Kind::Dynamic,
        "follows the hot spots through a join",
    ),
];

/// The entry of `name` in [`TABLE`].
pub fn entry_of(name: &str) -> Option<&'static Entry> {
    TABLE.iter().find(|e| e.name == name)
}

/// The names of [`TABLE`], in order.
pub fn names() -> Vec<&'static str> {
    TABLE.iter().map(|e| e.name).collect()
}

/// Seed of the default user draw.
pub const DEFAULT_USER_SEED: u64 = 1;

/// A scenario file that cannot be used: where and why, on one line.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The file.
    pub file: String,
    /// The field (e.g. `users.sigma`), or `line:col` for a syntax error.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}: {}", self.file, self.field, self.reason)
    }
}

impl std::error::Error for ScenarioError {}

/// The `[users]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UsersSection {
    /// Seed of the draw.
    pub seed: u64,
    /// Hot-spot spread σ, units.
    pub sigma: f64,
    /// Hot-spot centres at snapshot 1.
    pub centres: Vec<[f64; 2]>,
    /// Users per hot spot.
    pub spot_counts: Vec<usize>,
    /// Uniform users.
    pub uniform: usize,
    /// Whether the hot spots move (paper, "Dynamic User Distribution").
    pub dynamic: bool,
    /// Distance from the area's centre at which moving spots stop, units.
    pub gather_distance: f64,
    /// Snapshot (1-based) shown in each segment.
    pub schedule: Vec<usize>,
    /// Epochs per segment.
    pub segment_epochs: u32,
    /// Users listed explicitly, instead of drawn.
    pub points: Option<Vec<[f64; 2]>>,
    /// A CSV file (header `x,y`, relative to the scenario file) of users.
    pub csv: Option<String>,
}

impl Default for UsersSection {
    fn default() -> Self {
        let m = Motion::default();
        Self {
            seed: DEFAULT_USER_SEED,
            sigma: DEFAULT_SIGMA,
            centres: vec![[2.0, 2.0], [2.0, 8.0], [8.0, 2.0], [8.0, 8.0]],
            spot_counts: vec![18, 17, 18, 17],
            uniform: 30,
            dynamic: false,
            gather_distance: m.gather_distance,
            schedule: m.schedule,
            segment_epochs: m.segment_epochs,
            points: None,
            csv: None,
        }
    }
}

/// One `[[uavs]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavSection {
    /// Start x, units.
    pub x: f64,
    /// Start y, units.
    pub y: f64,
    /// Battery at epoch 0, unit·s (default E_cap).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<f64>,
    /// Launch epoch t_c of a UAV that starts on the ground.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub launch: Option<u32>,
}

/// A scenario file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short name, e.g. `quit-n5`.
    pub name: String,
    /// One sentence on what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Third block of the state: `energy` or `altitude` (default: `altitude`
    /// when a UAV launches during the episode, else `energy`).
    #[serde(default)]
    pub layout: Option<Block>,
    /// Whether the epoch is appended to the state (default: when users move).
    #[serde(default)]
    pub time_in_state: Option<bool>,
    /// Overrides of MODEL.md's constants.
    #[serde(default)]
    pub params: Params,
    /// The users.
    #[serde(default)]
    pub users: UsersSection,
    /// The UAVs, UAV 1 first.
    pub uavs: Vec<UavSection>,
    /// Trainer hyper-parameters for this scenario (names of
    /// `learn::TrainConfig`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train: Option<toml::Table>,
}

/// A loaded, validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Where it was read from.
    pub path: PathBuf,
    /// The file as parsed.
    pub file: ScenarioFile,
    /// The environment it defines.
    pub config: Arc<EnvConfig>,
}

fn err(file: &str, field: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError {
        file: file.to_string(),
        field: field.into(),
        reason: reason.into(),
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    (line, col)
}

/// The dotted key written on line `line` (1-based) of `text`, with its
/// table, e.g. `uavs.x` for `x = …` under `[[uavs]]`.
fn key_at(text: &str, line: usize) -> Option<String> {
    let lines: Vec<&str> = text.lines().collect();
    let here = lines.get(line.checked_sub(1)?)?;
    let (key, _) = here.split_once('=')?;
    let key = key.trim();
    if key.is_empty() || key.starts_with('#') {
        return None;
    }
    let table = lines[..line - 1]
        .iter()
        .rev()
        .map(|l| l.trim())
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key.to_string(),
    })
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| err(&name, "file", format!("cannot read: {e}")))?;
        Self::parse(&text, path)
    }

    /// Parses and validates scenario text; `path` names it in errors and
    /// anchors a relative `users.csv`.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let name = path.display().to_string();
        let file: ScenarioFile = toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .map(|s| {
                    let (l, c) = line_col(text, s.start);
                    match key_at(text, l) {
                        Some(k) => format!("{l}:{c}: {k}"),
                        None => format!("{l}:{c}"),
                    }
                })
                .unwrap_or_else(|| "toml".to_string());
            let msg = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
            err(&name, at, msg)
        })?;
        let config = build(&file, path).map_err(|(field, reason)| err(&name, field, reason))?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
            config: Arc::new(config),
        })
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        &self.file.name
    }
}

type FieldError = (String, String);

fn check_inside(field: String, p: [f64; 2], side: f64) -> Result<Point, FieldError> {
    let pt = Point::new(p[0], p[1]);
    if !pt.is_finite() || !pt.inside_square(side) {
        return Err((
            field,
            format!("outside the area [0, {side}]² (got ({}, {}))", p[0], p[1]),
        ));
    }
    Ok(pt)
}

fn build(file: &ScenarioFile, path: &Path) -> Result<EnvConfig, FieldError> {
    if file.name.trim().is_empty() {
        return Err(("name".into(), "must not be empty".into()));
    }
    let p = &file.params;
    p.validate()
        .map_err(|e| (format!("params.{}", e.field), e.reason))?;
    let side = p.area_side;

    // UAVs.
    if file.uavs.is_empty() || file.uavs.len() > MAX_UAVS {
        return Err((
            "uavs".into(),
            format!(
                "a scenario has 1 to {MAX_UAVS} UAVs (got {})",
                file.uavs.len()
            ),
        ));
    }
    let mut uavs = Vec::with_capacity(file.uavs.len());
    for (i, u) in file.uavs.iter().enumerate() {
        let pos = check_inside(format!("uavs[{i}]"), [u.x, u.y], side)?;
        let energy = u.energy.unwrap_or(p.e_cap);
        if !(energy.is_finite() && energy > 0.0 && energy <= p.e_cap) {
            return Err((
                format!("uavs[{i}].energy"),
                format!("must be in (0, E_cap = {}] (got {energy})", p.e_cap),
            ));
        }
        if let Some(t) = u.launch {
            if t >= p.horizon {
                return Err((
                    format!("uavs[{i}].launch"),
                    format!("epoch {t} is past the horizon N_T = {}", p.horizon),
                ));
            }
        } else if energy <= p.e_thre {
            return Err((
                format!("uavs[{i}].energy"),
                format!(
                    "a serving UAV must start above E_Thre = {} (got {energy})",
                    p.e_thre
                ),
            ));
        }
        uavs.push(UavInit {
            pos,
            energy,
            launch: u.launch,
        });
    }

    // Users.
    let us = &file.users;
    let explicit = match (&us.points, &us.csv) {
        (Some(_), Some(_)) => {
            return Err((
                "users".into(),
                "give either `points` or `csv`, not both".into(),
            ));
        }
        (Some(pts), None) => Some(
            pts.iter()
                .enumerate()
                .map(|(i, q)| check_inside(format!("users.points[{i}]"), *q, side))
                .collect::<Result<Vec<_>, _>>()?,
        ),
        (None, Some(csv)) => {
            let base = path.parent().unwrap_or(Path::new("."));
            let csv_path = base.join(csv);
            let pts = crate::points::read_points(&csv_path)
                .map_err(|e| ("users.csv".to_string(), format!("{e:#}")))?;
            for (i, q) in pts.iter().enumerate() {
                check_inside(format!("users.csv row {}", i + 1), [q.x, q.y], side)?;
            }
            Some(pts)
        }
        (None, None) => None,
    };
    let crowd = match explicit {
        Some(pts) => {
            if us.dynamic {
                return Err((
                    "users.dynamic".into(),
                    "moving hot spots need drawn users, not an explicit list".into(),
                ));
            }
            Crowd::fixed(pts)
        }
        None => {
            if !(us.sigma.is_finite() && us.sigma > 0.0) {
                return Err((
                    "users.sigma".into(),
                    format!("must be > 0 (got {})", us.sigma),
                ));
            }
            if us.centres.len() != us.spot_counts.len() {
                return Err((
                    "users.spot_counts".into(),
                    format!(
                        "needs one count per centre ({} centres, {} counts)",
                        us.centres.len(),
                        us.spot_counts.len()
                    ),
                ));
            }
            let centres = us
                .centres
                .iter()
                .enumerate()
                .map(|(i, c)| check_inside(format!("users.centres[{i}]"), *c, side))
                .collect::<Result<Vec<_>, _>>()?;
            let layout = CrowdLayout {
                area_side: side,
                centres,
                spot_counts: us.spot_counts.clone(),
                sigma: us.sigma,
                uniform: us.uniform,
                seed: us.seed,
            };
            let crowd = Crowd::generate(&layout);
            if us.dynamic {
                let snapshots = 4;
                if !(us.gather_distance.is_finite() && us.gather_distance >= 0.0) {
                    return Err((
                        "users.gather_distance".into(),
                        format!("must be >= 0 (got {})", us.gather_distance),
                    ));
                }
                if us.segment_epochs == 0 {
                    return Err(("users.segment_epochs".into(), "must be >= 1".into()));
                }
                if us.schedule.is_empty() {
                    return Err(("users.schedule".into(), "must not be empty".into()));
                }
                if let Some(bad) = us.schedule.iter().find(|&&s| s == 0 || s > snapshots) {
                    return Err((
                        "users.schedule".into(),
                        format!("snapshots are 1..={snapshots} (got {bad})"),
                    ));
                }
                crowd.with_motion(Motion {
                    gather_point: Point::new(side / 2.0, side / 2.0),
                    gather_distance: us.gather_distance,
                    snapshots,
                    schedule: us.schedule.clone(),
                    segment_epochs: us.segment_epochs,
                })
            } else {
                crowd
            }
        }
    };
    if crowd.is_empty() || crowd.len() > 10_000 {
        return Err((
            "users".into(),
            format!("a scenario has 1 to 10000 users (got {})", crowd.len()),
        ));
    }

    if let Some(t) = &file.train {
        let defaults = crate::learn::TrainConfig::default();
        let sets: Vec<String> = t.iter().map(|(k, v)| format!("{k}={v}")).collect();
        defaults
            .with_overrides(&sets)
            .map_err(|e| ("train".to_string(), e))?;
    }
    let any_launch = uavs.iter().any(|u| u.launch.is_some());
    let layout = StateLayout {
        block: file.layout.unwrap_or(if any_launch {
            Block::Altitude
        } else {
            Block::Energy
        }),
        time: file.time_in_state.unwrap_or(us.dynamic),
    };
    Ok(EnvConfig {
        name: file.name.clone(),
        params: p.clone(),
        crowd,
        uavs,
        layout,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        Scenario::parse(text, Path::new("t.toml"))
    }

    const OK: &str = "name = \"t\"\n[[uavs]]\nx = 5.0\ny = 5.0\n";

    #[test]
    fn minimal_scenario_uses_defaults() {
        let s = parse(OK).unwrap();
        assert_eq!(s.config.crowd.len(), 100);
        assert_eq!(s.config.uavs[0].energy, 2000.0);
        assert_eq!(s.config.layout.block, Block::Energy);
        assert!(!s.config.layout.time);
    }

    #[test]
    fn unknown_key_is_one_line_with_position() {
        let e = parse("name = \"t\"\nbogus = 1\n[[uavs]]\nx = 5.0\ny = 5.0\n").unwrap_err();
        let s = e.to_string();
        assert!(
            s.starts_with("t.toml: 2:1: bogus: unknown field `bogus`"),
            "{s}"
        );
        assert!(!s.contains('\n'));
        let e =
            parse("name = \"t\"\n[users]\nsigmaa = 1\n[[uavs]]\nx = 5.0\ny = 5.0\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `sigmaa`"), "{e}");
        let e =
            parse("name = \"t\"\n[params]\nbeta2 = 1\n[[uavs]]\nx = 5.0\ny = 5.0\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `beta2`"), "{e}");
    }

    #[test]
    fn out_of_range_fields_are_named() {
        let e = parse(&format!("{OK}[users]\nsigma = 0.0\n")).unwrap_err();
        assert_eq!(e.to_string(), "t.toml: users.sigma: must be > 0 (got 0)");
        let e = parse("name = \"t\"\n[[uavs]]\nx = 11.0\ny = 5.0\n").unwrap_err();
        assert_eq!(e.field, "uavs[0]");
        assert!(e.reason.contains("outside the area"));
        let e = parse("name = \"t\"\n[[uavs]]\nx = 1.0\ny = 5.0\nlaunch = 100\n").unwrap_err();
        assert_eq!(e.field, "uavs[0].launch");
        assert!(e.reason.contains("past the horizon"));
        let many: String = (0..17).map(|_| "[[uavs]]\nx = 1.0\ny = 1.0\n").collect();
        let e = parse(&format!("name = \"t\"\n{many}")).unwrap_err();
        assert_eq!(e.field, "uavs");
        assert!(e.reason.contains("got 17"));
        let e = parse("name = \"t\"\n[[uavs]]\nx = \"east\"\ny = 1.0\n").unwrap_err();
        assert_eq!(e.field, "3:5: uavs.x");
        assert!(e.reason.contains("expected f64"), "{e}");
        let e = parse(&format!("{OK}[params]\nd_max = -1.0\n")).unwrap_err();
        assert_eq!(e.field, "params.d_max");
    }

    #[test]
    fn join_layout_is_altitude() {
        let s = parse(&format!("{OK}[[uavs]]\nx = 5.0\ny = 5.0\nlaunch = 11\n")).unwrap();
        assert_eq!(s.config.layout.block, Block::Altitude);
    }
}
