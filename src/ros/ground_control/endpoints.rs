//! The node's endpoints: every subscription and publisher it opens, and
//! the one stream of [`Input`]s the subscriptions are read as.

use super::*;

/// One message that reached the node, or why it could not be read.
pub(super) enum Input {
    Reading(usize, Result<(Option<Time>, Reading), ReadError>),
    /// A `/fleet/status` and the GUID of the writer that sent it.
    Status(Result<(FleetStatus, ros2_client::gid::Gid), ReadError>),
    /// The fleet's constants (`/fleet/constants`).
    Constants(Result<FleetConstants, ReadError>),
    /// A `/users` message: its stamp and the users, metres.
    Users(Result<(Time, Vec<(f64, f64)>), ReadError>),
    /// A message read but refused, with the warning to log.
    Refused(String),
    /// A call to a lifecycle service.
    Lifecycle(lifecycle::Call),
    /// A `/diagnostics` message and its writer: the bound fleet's says
    /// which controller it takes commands from.
    Diagnostics(DiagnosticArray, ros2_client::gid::Gid),
    /// A reading, `/users` or `/fleet/constants` and the GUID of its writer:
    /// taken only from the bound fleet's participant.
    Fleet(ros2_client::gid::Gid, Box<Input>),
}

/// The writer of a message read.
pub(super) fn writer_of<M, E>(
    r: &Result<(M, ros2_client::MessageInfo), E>,
) -> Option<ros2_client::gid::Gid> {
    r.as_ref().ok().map(|(_, i)| i.publisher_gid())
}

/// `input` tagged with its writer, when known.
pub(super) fn from_writer(writer: Option<ros2_client::gid::Gid>, input: Input) -> Input {
    match writer {
        Some(w) => Input::Fleet(w, Box::new(input)),
        None => input,
    }
}

/// Every topic the node reads or writes, UAVs in the policy's order.
pub(super) struct Endpoints {
    pub(super) poses: Vec<ros2_client::Subscription<PoseStamped>>,
    pub(super) batteries: Vec<ros2_client::Subscription<BatteryState>>,
    pub(super) altitudes: Vec<ros2_client::Subscription<Float64>>,
    pub(super) cmds: Vec<ros2_client::Publisher<MoveCommand>>,
    pub(super) status: ros2_client::Subscription<FleetStatus>,
    pub(super) users: ros2_client::Subscription<PoseArray>,
    pub(super) constants: ros2_client::Subscription<FleetConstants>,
    /// `/diagnostics`, once a second.
    pub(super) diagnostics: ros2_client::Publisher<DiagnosticArray>,
    /// `/diagnostics` read: the fleet's says whose commands it takes.
    pub(super) fleet_diagnostics: ros2_client::Subscription<DiagnosticArray>,
    /// The lifecycle services and `~/transition_event`.
    pub(super) lifecycle: lifecycle::Services,
}

impl Endpoints {
    pub(super) fn open(
        ros: &mut RosNode,
        naming: &Naming<'_>,
        names: &[String],
    ) -> Result<Self, RosError> {
        let qos = qos_reliable();
        let states = qos_states();
        let (mut poses, mut batteries, mut altitudes, mut cmds) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for name in names {
            let t = UavTopics::of(naming, name)?;
            poses.push(ros.subscription(&t.pose, &states)?);
            batteries.push(ros.subscription(&t.battery, &states)?);
            altitudes.push(ros.subscription(&t.altitude, &states)?);
            cmds.push(ros.publisher(&t.cmd, &qos)?);
        }
        let status = ros.subscription::<FleetStatus>(&naming.topic(FLEET_STATUS)?, &qos)?;
        let users = ros.subscription::<PoseArray>(&naming.topic(USERS)?, &states)?;
        let constants =
            ros.subscription::<FleetConstants>(&naming.topic(FLEET_CONSTANTS)?, &qos_latched())?;
        let diagnostics = ros.publisher::<DiagnosticArray>(&naming.topic(DIAGNOSTICS)?, &qos)?;
        let fleet_diagnostics =
            ros.subscription::<DiagnosticArray>(&naming.topic(DIAGNOSTICS)?, &qos)?;
        let lifecycle = lifecycle::Services::open(ros)?;
        Ok(Self {
            fleet_diagnostics,
            lifecycle,
            constants,
            diagnostics,
            poses,
            batteries,
            altitudes,
            cmds,
            status,
            users,
        })
    }

    /// Every subscription merged into one stream of [`Input`]s.
    pub(super) fn inputs<'a>(
        &'a self,
        names: &'a [String],
        frame_id: &'a str,
    ) -> futures::stream::SelectAll<BoxStream<'a, Input>> {
        let mut streams = self.uav_inputs(names, frame_id);
        streams.extend(self.fleet_inputs(frame_id));
        select_all(streams)
    }

    /// Each UAV's pose, battery and altitude readings (a pose in another
    /// frame refused).
    fn uav_inputs<'a>(
        &'a self,
        names: &'a [String],
        frame_id: &'a str,
    ) -> Vec<BoxStream<'a, Input>> {
        let mut streams: Vec<BoxStream<'_, Input>> = Vec::new();
        for (k, s) in self.poses.iter().enumerate() {
            let s = s.async_stream().map(move |r| {
                match r {
                    // A pose in another frame would be read as a map position.
                    Ok((m, _)) if m.header.frame_id != frame_id => Input::Refused(format!(
                        "dropped {}/pose: frame_id `{}` is not `{frame_id}`",
                        names[k], m.header.frame_id
                    )),
                    r => {
                        let writer = writer_of(&r);
                        let r = r.map(|(m, _)| {
                            let p = m.pose.position;
                            let reading = Reading::Pose {
                                x: p.x,
                                y: p.y,
                                z: p.z,
                            };
                            (Some(m.header.stamp), reading)
                        });
                        from_writer(writer, Input::Reading(k, r.map_err(ReadError::of)))
                    }
                }
            });
            streams.push(s.boxed());
        }
        for (k, s) in self.batteries.iter().enumerate() {
            let s = s.async_stream().map(move |r| {
                let writer = writer_of(&r);
                let r = r.map(|(m, _)| {
                    let reading = Reading::Battery {
                        percentage: m.percentage,
                    };
                    (Some(m.header.stamp), reading)
                });
                from_writer(writer, Input::Reading(k, r.map_err(ReadError::of)))
            });
            streams.push(s.boxed());
        }
        for (k, s) in self.altitudes.iter().enumerate() {
            let s = s.async_stream().map(move |r| {
                let writer = writer_of(&r);
                let r = r.map(|(m, _)| (None, Reading::Altitude { metres: m.data }));
                from_writer(writer, Input::Reading(k, r.map_err(ReadError::of)))
            });
            streams.push(s.boxed());
        }
        streams
    }

    /// The fleet's status, users, constants and diagnostics, and the
    /// lifecycle calls.
    fn fleet_inputs<'a>(&'a self, frame_id: &'a str) -> Vec<BoxStream<'a, Input>> {
        let mut streams: Vec<BoxStream<'_, Input>> = Vec::new();
        let status = self.status.async_stream().map(move |r| {
            Input::Status(
                r.map(|(m, i)| (m, i.publisher_gid()))
                    .map_err(ReadError::of),
            )
        });
        streams.push(status.boxed());
        let users = self.users.async_stream().map(move |r| match r {
            Ok((m, _)) if m.header.frame_id != frame_id => Input::Refused(format!(
                "dropped /users: frame_id `{}` is not `{frame_id}`",
                m.header.frame_id
            )),
            r => {
                let writer = writer_of(&r);
                let users = r
                    .map(|(m, _)| {
                        let pts = m
                            .poses
                            .iter()
                            .map(|p| (p.position.x, p.position.y))
                            .collect();
                        (m.header.stamp, pts)
                    })
                    .map_err(ReadError::of);
                from_writer(writer, Input::Users(users))
            }
        });
        streams.push(users.boxed());
        let constants = self.constants.async_stream().map(|r| {
            let writer = writer_of(&r);
            from_writer(
                writer,
                Input::Constants(r.map(|(m, _)| m).map_err(ReadError::of)),
            )
        });
        streams.push(constants.boxed());
        // Unreadable diagnostics are other nodes' business: skipped.
        let diagnostics = self.fleet_diagnostics.async_stream().filter_map(|r| {
            futures::future::ready(
                r.ok()
                    .map(|(m, i)| Input::Diagnostics(m, i.publisher_gid())),
            )
        });
        streams.push(diagnostics.boxed());
        for calls in self.lifecycle.calls() {
            streams.push(calls.map(Input::Lifecycle).boxed());
        }
        streams
    }
}
