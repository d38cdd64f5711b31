//! Rate limits for log lines: per cause (the first line of a kind, then a
//! count every few seconds) and overall (at most so many lines a second).
//!
//! A flood of bad messages (a stranger's commands, a broken clock) then
//! costs a few lines, not megabytes, and nothing it says is lost: the
//! counts tell how many were held back.

use std::collections::HashMap;
use std::time::{Duration, Instant};

/// Lines of one cause after the first are held back for this long, then
/// one goes out with the count.
pub const PER_CAUSE: Duration = Duration::from_secs(5);

/// At most this many lines a second, whatever their cause.
pub const PER_SECOND: u32 = 20;

/// Causes remembered at most (a flood of distinct ones is still cut by the
/// per-second limit).
const CAUSES: usize = 1024;

/// The cause of a line: its words, with the numbers and the ids (DDS GUID
/// prefixes, in hex) in it blanked (`epoch 12`, `epoch 13` are one cause;
/// `uav1/cmd`, `uav2/cmd` two).
pub fn cause(line: &str) -> String {
    line.split_whitespace()
        .map(|w| {
            let bare = w.trim_matches(|c: char| !c.is_alphanumeric() && c != '-' && c != '.');
            if !bare.is_empty() && (bare.parse::<f64>().is_ok() || is_id(bare)) {
                "#"
            } else {
                w
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// A DDS id: 8 hex digits or more (a GUID prefix is 24). Each restarted
/// peer brings a new one, and its lines are one cause.
fn is_id(word: &str) -> bool {
    word.len() >= 8 && word.bytes().all(|b| b.is_ascii_hexdigit())
}

#[derive(Debug)]
struct Held {
    /// When the last line of this cause went out.
    sent: Instant,
    /// Lines of it held back since.
    held: u64,
}

/// The limiter's state.
#[derive(Debug)]
pub struct Limiter {
    window: Instant,
    lines: u32,
    /// Lines held back by the per-second limit since the last one out.
    over: u64,
    causes: HashMap<String, Held>,
}

impl Default for Limiter {
    fn default() -> Self {
        Self::new(Instant::now())
    }
}

impl Limiter {
    /// A limiter whose first second starts at `now`.
    pub fn new(now: Instant) -> Self {
        Self {
            window: now,
            lines: 0,
            over: 0,
            causes: HashMap::new(),
        }
    }

    /// `line` goes out whatever the flood (a node's last word, its
    /// summary), with what was held back before it.
    pub fn always(&mut self, line: &str) -> String {
        let over = std::mem::take(&mut self.over);
        if over > 0 {
            format!("{line} ({over} other lines held back)")
        } else {
            line.to_string()
        }
    }

    /// Whether `line` may go out at `now`: `Some(text)` (the line, with what
    /// was held back before it), or `None` (held back, and counted).
    /// `per_cause` false skips the per-cause limit (a state change the log
    /// must show each time; the per-second limit still applies).
    pub fn admit(&mut self, line: &str, now: Instant, per_cause: bool) -> Option<String> {
        let key = if per_cause {
            cause(line)
        } else {
            String::new()
        };
        let mut note = Vec::new();
        match self.causes.get_mut(&key).filter(|_| per_cause) {
            Some(h) if now.duration_since(h.sent) < PER_CAUSE => {
                h.held += 1;
                return None;
            }
            Some(h) => {
                if h.held > 0 {
                    note.push(format!(
                        "{} more like it in {:.0} s",
                        h.held,
                        now.duration_since(h.sent).as_secs_f64()
                    ));
                }
                h.sent = now;
                h.held = 0;
            }
            None if !per_cause => {}
            None => {
                if self.causes.len() >= CAUSES {
                    self.causes.clear();
                }
                self.causes.insert(key.clone(), Held { sent: now, held: 0 });
            }
        }
        if now.duration_since(self.window) >= Duration::from_secs(1) {
            self.window = now;
            self.lines = 0;
        }
        if self.lines >= PER_SECOND {
            self.over += 1;
            // Not sent: the cause may go out again at once.
            if let Some(h) = self.causes.get_mut(&key).filter(|_| per_cause) {
                h.sent = now - PER_CAUSE;
            }
            return None;
        }
        self.lines += 1;
        let over = std::mem::take(&mut self.over);
        if over > 0 {
            note.push(format!("{over} other lines held back"));
        }
        Some(if note.is_empty() {
            line.to_string()
        } else {
            format!("{line} ({})", note.join("; "))
        })
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_last_word_goes_out_through_a_flood() {
        let t = Instant::now();
        let mut l = Limiter::new(t);
        for k in 0..1000 {
            l.admit(&format!("warning {k}"), t, false);
        }
        assert!(l.admit("one more", t, false).is_none());
        let last = l.always("stopped (done)");
        assert!(last.starts_with("stopped (done)"), "{last}");
        assert!(last.contains("other lines held back"), "{last}");
    }

    use super::*;

    #[test]
    fn numbers_do_not_make_a_new_cause_but_names_do() {
        assert_eq!(cause("epoch 12: late"), cause("epoch 13: late"));
        assert_eq!(
            cause("uav1/cmd from participant 0112e557dd68cf157078b666 ignored"),
            cause("uav1/cmd from participant 01107ae839133dcb5e86dd40 ignored")
        );
        assert_ne!(cause("cannot read"), cause("cannot decode"));
        assert_ne!(cause("uav1/cmd ignored"), cause("uav2/cmd ignored"));
        assert_eq!(cause("got -1.5e3 m"), "got # m");
    }

    #[test]
    fn a_flood_of_one_cause_is_the_first_line_then_a_count() {
        let t0 = Instant::now();
        let mut l = Limiter::new(t0);
        assert!(l.admit("epoch 1: dropped", t0, true).is_some());
        let later = |ms| t0 + Duration::from_millis(ms);
        for i in 0..1000 {
            assert!(
                l.admit(&format!("epoch {i}: dropped"), later(i), true)
                    .is_none()
            );
        }
        let out = l.admit("epoch 9: dropped", later(5_001), true).unwrap();
        assert!(out.contains("1000 more like it"), "{out}");
        // A state change is not held back by its cause.
        assert!(l.admit("epoch 10: dropped", later(5_003), false).is_some());
        // Another cause is not held back by the first.
        assert!(l.admit("uav2/cmd ignored", later(5_002), true).is_some());
    }

    #[test]
    fn distinct_causes_are_cut_to_the_rate_and_counted() {
        let t0 = Instant::now();
        let mut l = Limiter::new(t0);
        let out = (0..50)
            .filter(|i| l.admit(&format!("cause{i}"), t0, true).is_some())
            .count();
        assert_eq!(out, PER_SECOND as usize);
        let next = l
            .admit("cause-next", t0 + Duration::from_secs(2), true)
            .unwrap();
        assert!(next.contains("30 other lines held back"), "{next}");
    }
}
