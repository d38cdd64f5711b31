//! Scenarios: the table of the 14 shipped ones, and scenario files (TOML)
//! → environment configurations, with one-line errors that name the file,
//! the field and what is wrong.
//!
//! - [`file`](mod@file): the file as written, and its TOML parse;
//! - [`family`]: the family of days a file stands for, one day per seed;
//! - `build`: the checks and the environment it defines;
//! - [`error`]: the error, [`ScenarioError`].

mod build;
pub mod error;
pub mod family;
pub mod file;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::env::EnvConfig;

pub use build::MAX_USERS;
pub use error::ScenarioError;
pub use file::{ScenarioFile, UavSection, UsersSection};

/// Hot-spot spread σ (units) calibrated so that the static optimum of the
/// default users for N = 3..6 lies within ±4 of the paper's 56/71/80/88
/// (docs/model.md, "Calibration of σ and the static optimum").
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
    /// Several lineup changes in one run, served by a policy schedule.
    Chain,
}

/// One scenario of the shipped table: its name in `bringup/scenarios/`, its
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

/// The 14 shipped scenarios.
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

/// The scenarios with several lineup changes, each served by a policy
/// schedule (`policies/NAME.schedule.toml`) made of one policy per change.
pub const CHAINS: [Entry; 1] = [entry(
    "chain-n5",
    Kind::Chain,
    "a different agent per change, sequentially",
)];

/// The entry of `name` in [`TABLE`] or [`CHAINS`].
pub fn entry_of(name: &str) -> Option<&'static Entry> {
    TABLE.iter().chain(&CHAINS).find(|e| e.name == name)
}

/// The names of [`TABLE`], in order.
pub fn names() -> Vec<&'static str> {
    TABLE.iter().map(|e| e.name).collect()
}

/// Seed of the default user draw.
pub const DEFAULT_USER_SEED: u64 = 1;

/// A loaded, validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Where it was read from.
    pub path: PathBuf,
    /// The file as parsed (for a drawn day, the drawn file).
    pub file: ScenarioFile,
    /// The environment it defines.
    pub config: Arc<EnvConfig>,
    /// The day of the file's family (0: the file as written).
    pub draw: u64,
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// ```
    /// use std::path::Path;
    /// use uavreg::scenario::Scenario;
    ///
    /// let s = Scenario::load(Path::new("bringup/scenarios/quit-n5.toml"))?;
    /// assert_eq!(s.config.uavs.len(), 5);
    /// // Another day of the same family: other users, another low battery.
    /// let day = s.drawn(7)?;
    /// assert_eq!(day.draw, 7);
    /// assert_ne!(day.config.crowd.initial(), s.config.crowd.initial());
    /// # Ok::<(), uavreg::scenario::ScenarioError>(())
    /// ```
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let name = path.display().to_string();
        let text =
            crate::files::read_text(path, crate::files::MAX_TEXT).map_err(|e| ScenarioError {
                file: name.clone(),
                field: "file".into(),
                reason: e.0,
            })?;
        Self::parse(&text, path)
    }

    /// Parses and validates scenario text; `path` names it in errors and
    /// anchors a relative `users.csv`.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let name = path.display().to_string();
        let file = file::parse(text, &name)?;
        let config = build::build(&file, path).map_err(|e| e.in_file(&name))?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
            config: Arc::new(config),
            draw: 0,
        })
    }

    /// The day of this scenario's family drawn from `seed` (docs/model.md,
    /// "Families of days"); seed 0 is the file as written. Draw from the
    /// scenario as loaded: a drawn day's file is the drawn one.
    pub fn drawn(&self, seed: u64) -> Result<Self, ScenarioError> {
        let kind = entry_of(&self.file.name).map(|e| e.kind);
        let file = family::draw(&self.file, kind, seed);
        let name = self.path.display().to_string();
        let config = build::build(&file, &self.path).map_err(|e| {
            let mut e = e.in_file(&name);
            e.reason = format!("{} (draw {seed})", e.reason);
            e
        })?;
        Ok(Self {
            path: self.path.clone(),
            file,
            config: Arc::new(config),
            draw: seed,
        })
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        &self.file.name
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Block;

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
