//! `uavreg bag repair DIR`: a recording cut short (kill -9, power loss) made
//! whole again, every message up to its last whole epoch kept.

use std::path::PathBuf;

use anyhow::Result;

use crate::ros::bag::repair::repair;

/// Options of `bag`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// What to do with the recording.
    #[command(subcommand)]
    pub action: Action,
}

/// What `bag` does.
#[derive(Debug, clap::Subcommand)]
pub enum Action {
    /// Rewrite a cut recording (fleet_sim's `--record DIR`) as a complete
    /// one that rosbag2, rosbags and Foxglove read; a whole one is kept as
    /// it is.
    Repair {
        /// The recording's folder.
        dir: PathBuf,
        /// Write the repaired recording into this new folder (another disk)
        /// and leave DIR as it is.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Runs `bag`.
pub fn run(a: Args) -> Result<()> {
    match a.action {
        Action::Repair { dir, out } => {
            let r = repair(&dir, out.as_deref())?;
            println!(
                "{}: {} messages{}",
                out.as_deref().unwrap_or(&dir).display(),
                r.messages,
                if r.was_cut {
                    " kept; the cut end was dropped"
                } else {
                    "; it was whole"
                }
            );
            Ok(())
        }
    }
}
