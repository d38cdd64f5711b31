//! `/fleet/markers` read back from a recording: one epoch's
//! `visualization_msgs/MarkerArray`, for `uavreg bag draw`.

use std::path::Path;

use mcap::read::{MessageStream, Options};

use crate::ros::error::BagError;
use crate::ros::msg::{MarkerArray, from_cdr};
use crate::ros::rcl::topics::FLEET_MARKERS;

/// The markers of epoch `epoch` in the recording in `dir` (the last epoch
/// recorded when `None`): the `epoch`-th `/fleet/markers` message, as
/// fleet_sim records one per epoch, and the epoch it is.
pub fn markers_at(dir: &Path, epoch: Option<u32>) -> Result<(u32, MarkerArray), BagError> {
    let path = dir.join(super::repair::mcap_file(dir)?);
    let bytes = crate::files::read_limited(&path, 64 << 30)
        .map_err(|e| BagError::new(path.display(), e))?;
    let stream = MessageStream::new_with_options(&bytes, Options::IgnoreEndMagic.into())
        .map_err(|e| BagError::new(path.display(), format!("not an MCAP file: {e}")))?;
    let mut found: Option<(u32, Vec<u8>)> = None;
    let mut n = 0u32;
    for m in stream {
        let Ok(m) = m else { break }; // a cut end: what came before stands
        if !m.channel.topic.ends_with(FLEET_MARKERS) {
            continue;
        }
        if epoch.is_none_or(|e| e == n) {
            found = Some((n, m.data.into_owned()));
            if epoch.is_some() {
                break;
            }
        }
        n += 1;
    }
    let (e, data) = found.ok_or_else(|| {
        BagError::new(
            path.display(),
            match epoch {
                Some(e) => format!("no /fleet/markers for epoch {e} ({n} epochs recorded)"),
                None => "no /fleet/markers recorded".to_string(),
            },
        )
    })?;
    let markers = from_cdr::<MarkerArray>(&data)
        .map_err(|e| BagError::new(path.display(), format!("/fleet/markers: {e}")))?;
    Ok((e, markers))
}
