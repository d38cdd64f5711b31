//! One fleet per domain: of two fleet_sims the newer stops.

use super::*;

/// One fleet per domain, and of two fleet_sims the newer one stops, at
/// any start spacing. Another participant's `/fleet/status` writer is
/// another fleet when it announces its start time (a fleet_sim: the newer
/// of the two stops, a tie broken by participant), or when its participant
/// announces a ROS 2 node (a fleet of another make, taken as the older).
/// A plain DDS program's writer is a stranger: warned about, ignored.
pub(super) fn alone(sim: &Sim<'_>) -> Result<(), RosError> {
    let (ros, io) = (sim.ros, sim.io);
    let dds_name = format!("rt{}", io.status_name);
    let me = (sim.started_ns, ros.participant_prefix());
    for (gid, user_data) in ros.remote_writers_on(&dds_name) {
        let other = participant_of(&gid);
        let older = match graph::started_of(&user_data) {
            Some(t) => (t, other) < me,
            None if graph::is_a_ros_participant(&ros.node, &other) => true,
            None => {
                ros.warn(&format!(
                    "a {} writer of participant {} that announces no ROS 2 node (not a fleet; a stranger on the domain) is ignored",
                    io.status_name,
                    hex(&other)
                ));
                continue;
            }
        };
        if older {
            return Err(RosError::Stopped(format!(
                "another fleet (participant {}, started first) already publishes {} on this domain: this newer one stops before epoch 0; run one fleet per domain or namespace",
                hex(&other),
                io.status_name
            )));
        }
        ros.warn(&format!(
            "a newer fleet (participant {}) publishes {} on this domain too: it stops, this one goes on",
            hex(&other),
            io.status_name
        ));
    }
    Ok(())
}
