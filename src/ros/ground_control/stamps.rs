//! Where a reading's stamp puts it: the epoch it belongs to, held while it
//! is ahead of the node's clock, dropped when it is back in time (and
//! replayed if the back-stamped readings turn out to start a new run).

use super::*;

/// How many readings from another participant than the bound fleet's are
/// held (a restarted fleet's epoch-0 states: three per UAV).
pub(super) const FOREIGN_HELD: usize = 256;

/// How long a message stamped ahead of the node's clock is held for the
/// clock to get there before it is dropped. `/clock` is best effort and read
/// by the spinner thread, so on a loaded machine it can lag a lockstep run's
/// states by several epochs; a forged stamp far ahead is still dropped.
pub(super) const AHEAD_WAIT: Duration = Duration::from_secs(2);

/// A message stamped ahead of the clock, held ([`AHEAD_WAIT`]).
pub(super) enum Ahead {
    /// A reading of UAV `k`.
    Reading(usize, Option<Time>, Reading),
    /// A `/users` message.
    Users(Time, Vec<(f64, f64)>),
}

impl Control<'_> {
    /// The latest epoch a reading may be stamped in: the one after the
    /// node's clock (the newest `/clock` on simulated time, else now), with
    /// `stale_after` epochs of slack (the spinner takes `/clock` on its own
    /// thread, and may lag the states a little).
    pub(super) fn latest_epoch(&self) -> u32 {
        let now = self.ros.node.time_now().to_nanos().max(0) as f64 * 1e-9;
        let c = self.decider.config();
        // The bound fleet's own epoch counts too: a `/clock` held back (a
        // stranger's flood of sec = 0, a lagging best-effort clock) does not
        // stall the run.
        epoch_of(now, c.epoch_period)
            .max(self.fleet_epoch.unwrap_or(0))
            .saturating_add(1)
            .saturating_add(c.stale_after)
    }

    /// Stores a reading and decides its epoch once every state is in.
    pub(super) fn on_reading(&mut self, k: usize, stamp: Option<Time>, reading: Reading) {
        if let Some(e) = stamp.and_then(|s| self.decider.epoch_of(s))
            && !self.stamp_taken(k, e, stamp, reading)
        {
            return;
        }
        match self.decider.ingest(k, stamp, reading) {
            Err(w) => self.refuse(&w.message),
            Ok(Ingest::Old) => {}
            Ok(Ingest::Stored(e)) => {
                if self.decider.decided().is_some_and(|d| e <= d) {
                    return;
                }
                self.pending.entry(e).or_insert_with(Instant::now);
                self.try_decide(e);
            }
        }
    }

    /// Holds a message stamped in epoch `e`, ahead of the clock, until the
    /// clock gets there or [`AHEAD_WAIT`] passes; dropped at once when as
    /// many are held as 16 epochs of the whole fleet would send.
    pub(super) fn hold_ahead(&mut self, e: u32, msg: Ahead) {
        if self.ahead.len() >= 16 * (3 * self.names.len() + 1) {
            self.drop_ahead(e, &msg);
        } else {
            self.ahead.push((Instant::now(), e, msg));
        }
    }

    /// Drops a message stamped ahead of the clock, with the warning.
    pub(super) fn drop_ahead(&mut self, e: u32, msg: &Ahead) {
        let latest = self.latest_epoch();
        let what = match msg {
            Ahead::Reading(k, ..) => format!("a reading of {}", self.names[*k]),
            Ahead::Users(..) => "/users".to_string(),
        };
        self.refuse(&format!(
            "dropped {what} stamped in epoch {e}: ahead of the clock (at most epoch {latest} is taken)"
        ));
    }

    /// Takes the held messages the clock has reached, and drops those
    /// held for [`AHEAD_WAIT`].
    pub(super) fn release_ahead(&mut self) {
        if self.ahead.is_empty() {
            return;
        }
        let latest = self.latest_epoch();
        for (since, e, msg) in std::mem::take(&mut self.ahead) {
            if e <= latest {
                match msg {
                    Ahead::Reading(k, stamp, reading) => self.on_reading(k, stamp, reading),
                    Ahead::Users(stamp, users) => self.on_users(stamp, &users),
                }
            } else if since.elapsed() >= AHEAD_WAIT {
                self.drop_ahead(e, &msg);
            } else {
                self.ahead.push((since, e, msg));
            }
        }
    }

    /// Whether a reading of UAV `k` stamped in epoch `e` is taken. Refused:
    /// an epoch past uint32 (wall-clock stamps in epochs under about 0.42 s:
    /// MoveCommand.epoch cannot say it); a stamp ahead of the clock (held
    /// for [`AHEAD_WAIT`] while the clock may catch up, then dropped: forged,
    /// or a broken clock, it would move the epoch there and stall the run);
    /// one back in time (held back: if such readings go on for
    /// `stale_after` epochs, they start a new run).
    pub(super) fn stamp_taken(
        &mut self,
        k: usize,
        e: u32,
        stamp: Option<Time>,
        reading: Reading,
    ) -> bool {
        let uav = &self.names[k];
        if e == u32::MAX {
            let why = format!(
                "dropped a reading of {uav}: its epoch does not fit MoveCommand.epoch (uint32) with epoch_period {} s; use longer epochs or simulated time",
                self.decider.config().epoch_period
            );
            self.refuse(&why);
            return false;
        }
        if e > self.latest_epoch() {
            self.hold_ahead(e, Ahead::Reading(k, stamp, reading));
            return false;
        }
        let (decided, stale_after) = (
            self.decider.decided().unwrap_or(0),
            self.decider.config().stale_after,
        );
        match self.decider.back_in_time(e) {
            Back::No => self.held_back.clear(),
            Back::Dropped => {
                let why = format!(
                    "dropped a reading of {uav} stamped in epoch {e}: back in time (epoch {decided} decided); {stale_after} epochs in a row would mean a new run"
                );
                if self.held_back.len() < 16 * self.names.len() {
                    self.held_back.push((k, stamp, reading));
                }
                self.refuse(&why);
                return false;
            }
            Back::Restart => self.new_run(&format!(
                "time went back from epoch {decided} to {e} for {stale_after} epochs in a row"
            )),
        }
        true
    }
}
