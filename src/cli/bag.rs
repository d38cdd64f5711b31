//! `uavreg bag repair DIR`: a recording cut short (kill -9, power loss) made
//! whole again, every message up to its last whole epoch kept. `uavreg bag
//! draw DIR`: one epoch of its `/fleet/markers` as an SVG.

use std::path::PathBuf;

use anyhow::Result;

use crate::report::plot::{FleetPicture, fleet_picture};
use crate::ros::bag::markers::markers_at;
use crate::ros::bag::repair::repair;
use crate::ros::msg::{ColorRGBA, Marker, MarkerArray};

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
    /// Draw one epoch of the recording's `/fleet/markers` from above, as
    /// RViz or Foxglove would: the UAVs, their coverage disks and tracks,
    /// and the users coloured by the UAV serving them.
    Draw {
        /// The recording's folder.
        dir: PathBuf,
        /// The epoch to draw (default: the last one recorded).
        #[arg(long)]
        epoch: Option<u32>,
        /// The SVG to write.
        #[arg(long)]
        out: PathBuf,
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
        Action::Draw { dir, epoch, out } => {
            let (e, markers) = markers_at(&dir, epoch)?;
            let picture = picture(&markers);
            let name = dir.file_name().map_or_else(
                || dir.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            let title = format!("{name}: /fleet/markers at epoch {e}");
            fleet_picture(&out, &title, &picture)?;
            println!(
                "{}: epoch {e}, {} UAVs, {} users",
                out.display(),
                picture.uavs.len(),
                picture.users.len()
            );
            Ok(())
        }
    }
}

fn rgb(c: &ColorRGBA) -> (u8, u8, u8) {
    let b = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    (b(c.r), b(c.g), b(c.b))
}

/// The markers as a picture: the area spans 0 to the farthest point drawn,
/// rounded up to 100 m.
fn picture(a: &MarkerArray) -> FleetPicture {
    let mut p = FleetPicture::default();
    let mut far: f64 = 0.0;
    let mut reach = |x: f64, y: f64| far = far.max(x).max(y);
    for m in &a.markers {
        let at = (m.pose.position.x, m.pose.position.y);
        match (m.ns.as_str(), m.kind) {
            ("coverage", Marker::CYLINDER) => {
                p.disks
                    .push((at, m.scale.x / 2.0, rgb(&m.color), f64::from(m.color.a)));
            }
            ("tracks", Marker::LINE_STRIP) => {
                let pts: Vec<(f64, f64)> = m.points.iter().map(|q| (q.x, q.y)).collect();
                pts.iter().for_each(|q| reach(q.0, q.1));
                p.tracks.push((pts, rgb(&m.color)));
            }
            ("users", Marker::POINTS) => {
                for (i, q) in m.points.iter().enumerate() {
                    reach(q.x, q.y);
                    let c = m.colors.get(i).unwrap_or(&m.color);
                    p.users.push(((q.x, q.y), rgb(c)));
                }
            }
            ("uavs", Marker::SPHERE) => {
                reach(at.0, at.1);
                let label = a
                    .markers
                    .iter()
                    .find(|l| l.ns == "labels" && l.id == m.id)
                    .map_or_else(String::new, |l| l.text.clone());
                p.uavs.push((at, rgb(&m.color), label));
            }
            _ => {}
        }
    }
    p.side = ((far / 100.0).ceil() * 100.0).max(100.0);
    p
}
