//! Policy schedules (`policies/NAME.schedule.toml`): one trained policy per
//! lineup change, in order, for a run with several changes.
//!
//! ```toml
//! format = "uavreg-schedule/1"
//! name = "chain-n5"
//! scenario = "../bringup/scenarios/chain-n5.toml"    # the run it serves: the fleet
//!
//! [[stages]]
//! policy = "quit-n5.toml"                            # a sidecar, relative to this file
//! trained_on = "../bringup/scenarios/quit-n5.toml"   # the scenario it was trained on
//! until = "quit"                                     # quit | join | end
//! # slots = ["uav1", "uav2", …]                     # optional: who fills each slot
//! ```
//!
//! The scenario a stage was trained on gives its slots: the positions the
//! policy started from, the slot of its quitter (the serving UAV that
//! started with the least battery) and of its joiner (the UAV that
//! launches). How the fleet fills them at run time is
//! [`control::schedule`](crate::control::schedule)'s job.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::file::{Policy, sha256_hex};
use crate::env::{EnvConfig, Status, Uav};
use crate::model::Point;
use crate::scenario::Scenario;

/// The `format` of a schedule file.
pub const SCHEDULE_FORMAT: &str = "uavreg-schedule/1";

/// A schedule file that cannot be used: the file and why, on one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {reason}")]
pub struct ScheduleError {
    /// The schedule file.
    pub file: String,
    /// What is wrong (naming the stage, 1-based, where one is at fault).
    pub reason: String,
}

/// Why one stage is not usable (the caller names the file and the stage).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct StageError(String);

/// What ends a stage: the change its policy was trained for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Until {
    /// A UAV in the stage's slots quits.
    Quit,
    /// The UAV in the joiner slot serves.
    Join,
    /// Nothing: the stage runs to the end of the episode.
    End,
}

impl Until {
    /// The name written in the file.
    pub fn name(self) -> &'static str {
        match self {
            Until::Quit => "quit",
            Until::Join => "join",
            Until::End => "end",
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScheduleFile {
    format: String,
    name: String,
    #[serde(default)]
    description: String,
    scenario: String,
    stages: Vec<StageFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StageFile {
    policy: String,
    trained_on: String,
    until: Until,
    #[serde(default)]
    slots: Option<Vec<String>>,
}

/// One stage: a policy, what its slots are, and what ends it.
#[derive(Debug, Clone)]
pub struct Stage {
    /// The policy it runs.
    pub policy: Policy,
    /// The scenario the policy was trained on.
    pub trained_on: PathBuf,
    /// What ends the stage.
    pub until: Until,
    /// The position each slot started from in training.
    pub starts: Vec<Point>,
    /// The slot of the UAV that quits (a quit policy's).
    pub quitter: Option<usize>,
    /// The slot of the UAV that joins (a join policy's).
    pub joiner: Option<usize>,
    /// The fleet UAVs named for the slots, in slot order, when the file
    /// names them; else the mapping rule fills them.
    pub slots: Option<Vec<String>>,
}

impl Stage {
    /// How many UAVs the stage's policy drives.
    pub fn len(&self) -> usize {
        self.starts.len()
    }

    /// Whether the policy drives no UAV (never, for a loaded stage).
    pub fn is_empty(&self) -> bool {
        self.starts.is_empty()
    }

    /// The sidecar's file name, for logs.
    pub fn label(&self) -> String {
        self.policy.path.file_name().map_or_else(
            || self.policy.meta.name.clone(),
            |n| n.to_string_lossy().into_owned(),
        )
    }
}

/// A loaded, checked schedule.
#[derive(Debug, Clone)]
pub struct Schedule {
    /// Where it was read from.
    pub path: PathBuf,
    /// Its name.
    pub name: String,
    /// One sentence on what it is for.
    pub description: String,
    /// The scenario it serves (its fleet), relative paths resolved.
    pub scenario: PathBuf,
    /// The stages, in order.
    pub stages: Vec<Stage>,
}

/// The slot of the quitter in a training scenario: the serving UAV that
/// starts with strictly the least battery.
fn quitter_of(config: &EnvConfig) -> Option<usize> {
    let serving: Vec<(usize, f64)> = config
        .uavs
        .iter()
        .enumerate()
        .filter(|(_, u)| u.launch.is_none())
        .map(|(i, u)| (i, u.energy))
        .collect();
    let (i, low) = serving.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1))?;
    serving.iter().any(|&(_, e)| e > low).then_some(i)
}

impl Schedule {
    /// Reads and checks a schedule file; the error is one line.
    pub fn load(path: &Path) -> Result<Self, ScheduleError> {
        let file = path.display().to_string();
        let bad = |reason: String| ScheduleError {
            file: file.clone(),
            reason,
        };
        let text = crate::files::read_text(path, crate::files::MAX_TEXT).map_err(|e| bad(e.0))?;
        let f: ScheduleFile = toml::from_str(&text).map_err(|e| {
            let msg = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
            bad(format!("not a schedule file: {msg}"))
        })?;
        if f.format != SCHEDULE_FORMAT {
            return Err(bad(format!(
                "format `{}` is not `{SCHEDULE_FORMAT}`",
                f.format
            )));
        }
        if f.stages.is_empty() {
            return Err(bad("a schedule needs at least one stage".into()));
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let last = f.stages.len() - 1;
        let stages = f
            .stages
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let stage =
                    Self::stage(base, s).map_err(|r| bad(format!("stage {}: {r}", k + 1)))?;
                if k < last && stage.until == Until::End {
                    return Err(bad(format!(
                        "stage {} never ends (until = \"end\") but stage {} follows",
                        k + 1,
                        k + 2
                    )));
                }
                Ok(stage)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            path: path.to_path_buf(),
            name: f.name,
            description: f.description,
            scenario: base.join(&f.scenario),
            stages,
        })
    }

    fn stage(base: &Path, s: &StageFile) -> Result<Stage, StageError> {
        let policy = Policy::load(&base.join(&s.policy)).map_err(|e| StageError(e.to_string()))?;
        let trained_on = base.join(&s.trained_on);
        let scenario = Scenario::load(&trained_on).map_err(|e| StageError(e.to_string()))?;
        policy
            .check_fits(&scenario.config, None)
            .map_err(|e| StageError(e.to_string()))?;
        let bytes = crate::files::read_limited(&trained_on, crate::files::MAX_TEXT)
            .map_err(|e| StageError(format!("{}: {e}", trained_on.display())))?;
        if sha256_hex(&bytes) != policy.meta.scenario.sha256 {
            return Err(StageError(format!(
                "{} was trained on another file than {}",
                s.policy, s.trained_on
            )));
        }
        let config = &scenario.config;
        let quitter = quitter_of(config);
        let joiner = config.uavs.iter().position(|u| u.launch.is_some());
        match s.until {
            Until::Quit if quitter.is_none() => {
                return Err(StageError(format!(
                    "until = \"quit\", but no UAV of {} starts with less battery than the others",
                    s.trained_on
                )));
            }
            Until::Join if joiner.is_none() => {
                return Err(StageError(format!(
                    "until = \"join\", but no UAV of {} launches",
                    s.trained_on
                )));
            }
            _ => {}
        }
        if let Some(names) = &s.slots
            && names.len() != config.uavs.len()
        {
            return Err(StageError(format!(
                "`slots` names {} UAVs but {} drives {}",
                names.len(),
                s.policy,
                config.uavs.len()
            )));
        }
        Ok(Stage {
            policy,
            trained_on,
            until: s.until,
            starts: config.uavs.iter().map(|u| u.pos).collect(),
            quitter,
            joiner,
            slots: s.slots.clone(),
        })
    }

    /// Checks that the schedule can drive the fleet `names` of `config`: each
    /// stage's slots can be filled when it starts (counting the UAVs that
    /// serve, wait or quit as the stages before it end), and every UAV named
    /// in `slots` exists.
    pub fn check(&self, config: &EnvConfig, names: &[String]) -> Result<(), ScheduleError> {
        let bad = |reason: String| ScheduleError {
            file: self.path.display().to_string(),
            reason,
        };
        let p = &config.params;
        let mut status: Vec<Status> = config
            .uavs
            .iter()
            .map(|u| Uav::start(u, p.altitude, p.h_min).status)
            .collect();
        for (k, stage) in self.stages.iter().enumerate() {
            if let Some(slots) = &stage.slots
                && let Some(unknown) = slots.iter().find(|n| !names.contains(n))
            {
                return Err(bad(format!(
                    "stage {}: unknown UAV `{unknown}` (the fleet has {})",
                    k + 1,
                    names.join(", ")
                )));
            }
            let count = |want: Status| status.iter().filter(|s| **s == want).count();
            let (serving, ascending) = (count(Status::Serving), count(Status::Ascending));
            let (flying, waiting) = (serving + ascending, count(Status::Waiting));
            let fits = match stage.joiner {
                // The joiner is the UAV climbing now, or one still waiting.
                Some(_) => {
                    (flying == stage.len() && ascending > 0)
                        || (flying + 1 == stage.len() && waiting > 0)
                }
                None => flying == stage.len(),
            };
            let joiner = usize::from(stage.joiner.is_some());
            if !fits {
                return Err(bad(format!(
                    "stage {}: {} drives {} UAVs{}, but the fleet then has {flying} flying and {waiting} waiting",
                    k + 1,
                    stage.label(),
                    stage.len(),
                    if joiner == 1 {
                        " (one of them joining)"
                    } else {
                        ""
                    }
                )));
            }
            match stage.until {
                Until::Quit => {
                    if let Some(s) = status.iter_mut().find(|s| **s == Status::Serving) {
                        *s = Status::Quit;
                    }
                }
                Until::Join => {
                    if let Some(s) = status
                        .iter_mut()
                        .find(|s| matches!(**s, Status::Waiting | Status::Ascending))
                    {
                        *s = Status::Serving;
                    }
                }
                Until::End => {}
            }
        }
        Ok(())
    }
}
