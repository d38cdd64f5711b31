//! The scenario file as written (TOML), and its parse with the line, the
//! column and the key of any syntax error.

use serde::{Deserialize, Serialize};

use super::error::ScenarioError;
use super::{DEFAULT_SIGMA, DEFAULT_USER_SEED};
use crate::env::Block;
use crate::model::params::Params;
use crate::model::users::Motion;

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
    /// Overrides of the model's constants (docs/model.md).
    #[serde(default)]
    pub params: Params,
    /// The users.
    #[serde(default)]
    pub users: UsersSection,
    /// The UAVs, UAV 1 first.
    pub uavs: Vec<UavSection>,
    /// Trainer hyper-parameters for this scenario (names of
    /// `learn::TrainConfig`), kept as data: the trainer checks them, as the
    /// scenario does not know the trainer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train: Option<toml::Table>,
}

/// Parses `text` as a scenario file; `file` names it in the error.
pub(super) fn parse(text: &str, file: &str) -> Result<ScenarioFile, ScenarioError> {
    toml::from_str(text).map_err(|e| {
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
        ScenarioError {
            file: file.to_string(),
            field: at,
            reason: msg,
        }
    })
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
