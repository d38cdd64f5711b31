//! The node's endpoints: the state publishers, the command readers and
//! what the graph says of them (matched, whose, abandoned), and the one
//! stream of commands.

use super::*;

/// Every topic the node writes or reads, UAVs in the scenario's order.
pub(super) struct Endpoints {
    pub(super) poses: Vec<ros2_client::Publisher<PoseStamped>>,
    pub(super) batteries: Vec<ros2_client::Publisher<BatteryState>>,
    pub(super) altitudes: Vec<ros2_client::Publisher<Float64>>,
    pub(super) cmds: Vec<ros2_client::Subscription<MoveCommand>>,
    pub(super) status: ros2_client::Publisher<FleetStatus>,
    /// `/users`, each epoch's users.
    pub(super) users: ros2_client::Publisher<PoseArray>,
    /// `/fleet/markers`, each epoch's fleet drawn.
    pub(super) markers: ros2_client::Publisher<MarkerArray>,
    /// `/fleet/constants`, once per run, latched.
    pub(super) constants: ros2_client::Publisher<FleetConstants>,
    /// `/diagnostics`, once a second.
    pub(super) diagnostics: ros2_client::Publisher<DiagnosticArray>,
    pub(super) clock: Option<ros2_client::Publisher<Clock>>,
    pub(super) topics: Vec<UavTopics>,
    pub(super) status_name: String,
    pub(super) users_name: String,
    pub(super) markers_name: String,
    pub(super) clock_name: String,
}

impl Endpoints {
    pub(super) fn open(
        ros: &mut RosNode,
        naming: &Naming<'_>,
        names: &[String],
        clock: bool,
    ) -> Result<Self, RosError> {
        let qos = qos_reliable();
        let topics = names
            .iter()
            .map(|name| UavTopics::of(naming, name))
            .collect::<Result<Vec<_>, _>>()?;
        let (mut poses, mut batteries, mut altitudes, mut cmds) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for t in &topics {
            poses.push(ros.publisher(&t.pose, &qos)?);
            batteries.push(ros.publisher(&t.battery, &qos)?);
            altitudes.push(ros.publisher(&t.altitude, &qos)?);
            cmds.push(ros.subscription(&t.cmd, &qos)?);
        }
        let status_name = naming.topic(FLEET_STATUS)?;
        let status = ros.publisher::<FleetStatus>(&status_name, &qos)?;
        let users_name = naming.topic(USERS)?;
        let users = ros.publisher::<PoseArray>(&users_name, &qos)?;
        let markers_name = naming.topic(FLEET_MARKERS)?;
        let markers = ros.publisher::<MarkerArray>(&markers_name, &qos)?;
        let constants =
            ros.publisher::<FleetConstants>(&naming.topic(FLEET_CONSTANTS)?, &qos_latched())?;
        let diagnostics = ros.publisher::<DiagnosticArray>(&naming.topic(DIAGNOSTICS)?, &qos)?;
        let clock_name = naming.topic(CLOCK)?;
        let clock = if clock {
            Some(ros.publisher::<Clock>(&clock_name, &qos_clock())?)
        } else {
            None
        };
        Ok(Self {
            poses,
            batteries,
            altitudes,
            cmds,
            status,
            users,
            markers,
            constants,
            diagnostics,
            clock,
            topics,
            status_name: status_name.to_string(),
            users_name: users_name.to_string(),
            markers_name: markers_name.to_string(),
            clock_name: clock_name.to_string(),
        })
    }

    /// Whether a controller is on every UAV topic: a writer on each cmd
    /// topic and a reader on each state topic.
    pub(super) fn controlled(&self, node: &ros2_client::Node) -> bool {
        self.cmds.iter().all(|s| s.get_publisher_count(node) > 0)
            && self
                .poses
                .iter()
                .all(|p| p.get_subscription_count(node) > 0)
            && self
                .altitudes
                .iter()
                .all(|p| p.get_subscription_count(node) > 0)
            && self
                .batteries
                .iter()
                .all(|p| p.get_subscription_count(node) > 0)
    }

    /// Readers matched on the UAVs' state topics, all UAVs together.
    pub(super) fn state_readers(&self, node: &ros2_client::Node) -> usize {
        self.poses
            .iter()
            .map(|p| p.get_subscription_count(node))
            .chain(
                self.batteries
                    .iter()
                    .map(|p| p.get_subscription_count(node)),
            )
            .chain(
                self.altitudes
                    .iter()
                    .map(|p| p.get_subscription_count(node)),
            )
            .sum()
    }

    /// Whether every cmd subscription has matched one of `writers` (the
    /// controller's, as the graph names them).
    pub(super) fn controlled_by(
        &self,
        node: &ros2_client::Node,
        writers: &HashSet<WriterGid>,
    ) -> bool {
        !writers.is_empty()
            && self.cmds.iter().all(|s| {
                s.matched_writers(node)
                    .iter()
                    .any(|g| writers.contains(&g.to_bytes()))
            })
    }

    /// Whether no controller writes on any cmd topic any more.
    pub(super) fn abandoned(&self, node: &ros2_client::Node) -> bool {
        self.cmds.iter().all(|s| s.get_publisher_count(node) == 0)
    }

    /// Waits, at most `max_wait` in all, until every reliable reader has
    /// acknowledged all that the state, `/users`, status, markers and
    /// diagnostics writers wrote; the topics still unacknowledged then. A
    /// lockstep run ends well before a slow reader (an echo) has taken it
    /// all in, and what was not yet acknowledged leaves with the process.
    pub(super) fn flush(&self, max_wait: Duration) -> Vec<String> {
        let deadline = Instant::now() + max_wait;
        let acked = |ok: Result<bool, _>| matches!(ok, Ok(true));
        let left = || deadline.saturating_duration_since(Instant::now());
        let mut late = Vec::new();
        let mut note = |ok: bool, name: &str| {
            if !ok {
                late.push(name.to_string());
            }
        };
        for (k, t) in self.topics.iter().enumerate() {
            note(
                acked(self.poses[k].wait_for_acknowledgments(left())),
                &t.pose.to_string(),
            );
            note(
                acked(self.batteries[k].wait_for_acknowledgments(left())),
                &t.battery.to_string(),
            );
            note(
                acked(self.altitudes[k].wait_for_acknowledgments(left())),
                &t.altitude.to_string(),
            );
        }
        note(
            acked(self.users.wait_for_acknowledgments(left())),
            &self.users_name,
        );
        note(
            acked(self.status.wait_for_acknowledgments(left())),
            &self.status_name,
        );
        note(
            acked(self.markers.wait_for_acknowledgments(left())),
            &self.markers_name,
        );
        note(
            acked(self.diagnostics.wait_for_acknowledgments(left())),
            DIAGNOSTICS,
        );
        late
    }

    /// Every cmd subscription merged into one stream, tagged by UAV, each
    /// command with the DDS participant that wrote it.
    pub(super) fn commands(&self) -> SelectAll<BoxStream<'_, Command>> {
        select_all(self.cmds.iter().enumerate().map(|(k, s)| {
            s.async_stream()
                .map(move |r| {
                    let r = r.map(|(m, info)| (m, writer_of(&info)));
                    (k, r.map_err(ReadError::of))
                })
                .boxed()
        }))
    }
}

pub(super) fn writer_of(info: &ros2_client::MessageInfo) -> WriterGid {
    info.publisher_gid().to_bytes16()
}
