//! The episode's loop: wait for the controller (and, in lockstep, for
//! discovery to settle), then publish, gather the commands, step.

use super::*;

/// Waits for the controller node's writers on every cmd topic before epoch
/// 0 (at most `wait_for_control` s), and then, in lockstep, until
/// `discovery_settle` s after the node started; `Some(why)` when a signal
/// came first.
///
/// The settling is for the readers that were on the graph before us: an
/// rclpy `echo` started first is matched by our writers 0.1 to 1.2 s after
/// we start (two clusters, about 0.75 s apart, whose cause we have not
/// found; RustDDS peers within 0.1 s), and a lockstep run reaches its last
/// epoch in well under a second. Without it such an echo lost the run's first epochs, or all of
/// them (docs/ros.md, "Discovery before the run").
async fn wait_for_control(
    sim: &Sim<'_>,
    signals: &mut ShutdownSignals,
) -> Result<Option<String>, RosError> {
    let (ros, io, opts, started) = (sim.ros, sim.io, sim.opts, sim.started);
    let wait = opts.wait_for_control;
    let t0 = Instant::now();
    // Give the spinner a moment to register our own readers and writers
    // (asked before that, ros2-client logs them as unknown).
    tokio::time::sleep(Duration::from_millis(100)).await;
    loop {
        if io.controlled(&ros.node)
            && io.controlled_by(
                &ros.node,
                &graph::writers_of(&ros.node, &sim.controller_node),
            )
        {
            // Let the other side finish matching our writers too.
            tokio::time::sleep(Duration::from_millis(300)).await;
            if opts.lockstep {
                let settle = Duration::from_secs_f64(opts.discovery_settle);
                let mut readers = io.state_readers(&ros.node);
                let mut last_match = started.elapsed();
                while started.elapsed() < settle {
                    tokio::select! {
                        _ = tokio::time::sleep(Duration::from_millis(10)) => {}
                        s = signals.recv() => return Ok(Some(s.to_string())),
                    }
                    let now = io.state_readers(&ros.node);
                    if now != readers {
                        (readers, last_match) = (now, started.elapsed());
                    }
                }
                ros.info(&format!(
                    "epoch 0 at {:.3} s: {readers} readers matched on the state topics, the last at {:.3} s",
                    started.elapsed().as_secs_f64(),
                    last_match.as_secs_f64()
                ));
            }
            return alone(sim).map(|()| None);
        }
        if t0.elapsed().as_secs_f64() > wait {
            ros.warn(&format!(
                "no writer of the node {} on every /uavK/cmd after {wait} s ({} writers of other participants there); starting anyway",
                sim.controller_node,
                io.cmds.iter().map(|c| c.get_publisher_count(&ros.node)).sum::<usize>()
            ));
            return alone(sim).map(|()| None);
        }
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_millis(20)) => {}
            s = signals.recv() => return Ok(Some(s.to_string())),
        }
    }
}

/// Runs the episode to its end (or a signal): publish, gather, step.
pub(super) async fn episode(sim: &mut Sim<'_>, signals: &mut ShutdownSignals) -> Outcome {
    if let Some(why) = wait_for_control(sim, signals).await? {
        return Ok(why);
    }
    let mut inputs = sim.io.commands();
    let start = Instant::now();
    loop {
        sim.publish_epoch(sim.holding, false)?;
        if sim.fleet.is_done() {
            return Ok("end of episode".to_string());
        }
        let deadline = tokio::time::Instant::now() + sim.gather_time(start);
        let lost = match gather(sim, &mut inputs, deadline, signals).await? {
            Gathered::Lost(lost) => lost,
            Gathered::Signalled(why) => return Ok(why),
        };
        match sim.settle(lost)? {
            Next::Step => sim.step()?,
            Next::Wait => {}
        }
    }
}

/// How an epoch's gathering of commands ended.
enum Gathered {
    /// Every command in, or the deadline passed (with why the controller is
    /// lost, when no writer is left).
    Lost(Option<String>),
    /// A shutdown signal.
    Signalled(String),
}

/// In lockstep, how long the epoch's states wait for every command before
/// they are published again (not recorded again; the altitudes, unstamped,
/// not at all). ground_control reads them
/// best effort, so one lost sample would otherwise cost the epoch a
/// decision on its timeout (2 s by default) without that UAV. Secured, the
/// first samples can also come before the reader holds the writer's keys.
const RESEND_AFTER: Duration = Duration::from_millis(500);

/// Takes this epoch's commands until every UAV has one (lockstep) or the
/// deadline passes; in lockstep, publishes the epoch's states again every
/// [`RESEND_AFTER`] while commands are missing.
async fn gather(
    sim: &mut Sim<'_>,
    inputs: &mut SelectAll<BoxStream<'_, Command>>,
    deadline: tokio::time::Instant,
    signals: &mut ShutdownSignals,
) -> Result<Gathered, RosError> {
    let now = sim.ros_epoch();
    let mut resend =
        tokio::time::interval_at(tokio::time::Instant::now() + RESEND_AFTER, RESEND_AFTER);
    let second = Duration::from_secs(1);
    let mut diagnose = tokio::time::interval_at(tokio::time::Instant::now() + second, second);
    loop {
        if sim.opts.lockstep && sim.fleet.all_commanded() {
            return Ok(Gathered::Lost(None));
        }
        tokio::select! {
            _ = resend.tick(), if sim.opts.lockstep => sim.publish_epoch(true, true)?,
            _ = diagnose.tick() => sim.diagnose(),
            got = inputs.next() => match got {
                None => return Ok(Gathered::Lost(None)),
                Some((k, Err(e))) => {
                    let uav = &sim.fleet.names()[k];
                    sim.ros.warn(&format!("unreadable {uav}/cmd dropped: {e}"));
                }
                Some((k, Ok((cmd, from)))) => sim.on_command(k, cmd, from)?,
            },
            _ = tokio::time::sleep_until(deadline) => {
                if sim.opts.lockstep && !sim.holding {
                    if sim.io.abandoned(&sim.ros.node) {
                        return Ok(Gathered::Lost(Some(format!(
                            "epoch {now}: no controller publishes on any /uavK/cmd any more"
                        ))));
                    }
                    sim.ros.warn(&format!(
                        "epoch {now}: no command from every UAV within the command timeout; the rest hover"
                    ));
                }
                return Ok(Gathered::Lost(None));
            }
            s = signals.recv() => return Ok(Gathered::Signalled(s.to_string())),
        }
    }
}
