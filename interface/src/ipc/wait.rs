//! How a process waits for its partner: nap, poll, then block with liveness checks, each wait
//! timed from the sender's cadence.

use std::time::Duration;

/// How often a blocked waiter checks that its partner is alive.
pub const LIVENESS_PERIOD: Duration = Duration::from_millis(20);

/// How long a participant may take to connect after its process starts: it builds its model
/// first (a DEM settles its packing), which can take minutes; a participant that dies meanwhile
/// is noticed at once, so the bound only catches one that hangs.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(1800);

/// How much earlier than a predicted message a napping waiter wakes: a timer wake-up on these
/// virtual machines takes some tens of microseconds.
pub(super) const WAKE_MARGIN: Duration = Duration::from_micros(100);

/// The share of a predicted wait slept through before polling starts. The prediction is the
/// shortest of the recent waits, and a coupled solver's steps take nearly the same time each, so
/// the nap rarely outlasts the message; the polling it leaves is what a partner on the same core
/// loses.
pub(super) const NAP_SHARE: f64 = 0.9;

/// A late wait sleeps until this multiple of the interval after the last message: a quarter
/// of a coupling step after the next one is due. Measured on the paper-size scene, serial
/// schemes on two CPUs: the beam took the DEM's reply 1.4-1.9 us (median) after it was sent
/// instead of 4.7-9.5 us with the coordinator polling for the same reply on the beam's core.
pub(super) const LATE_SHARE: f64 = 1.25;

/// Polling lasts until this multiple of the predicted wait (plus the spin budget): compute
/// times jitter by tens of percent on these machines, and a message that arrives after the
/// waiter has blocked costs a wake-up.
pub(super) const POLL_SHARE: f64 = 1.5;

/// Initial slice capacity of a publisher, in `f64`; it grows by powers of two.
pub(super) const INITIAL_SLICE: usize = 4096;

/// How a process waits for its next message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wait {
    /// Sleep through most of the predicted wait, then poll (yielding the core between polls)
    /// until a while after the message was due plus `spin`, then block. For a process whose
    /// core may be busy with a computing partner while it waits: the nap leaves the partner the
    /// core, and a poll that finds nothing yields it back at once.
    Poll {
        /// Extra polling beyond the prediction before blocking.
        spin: Duration,
    },
    /// Poll from the start, without the nap, then block as `Poll` does. For a process alone on
    /// its core, where polling disturbs nobody and a nap could end late.
    Spin {
        /// Extra polling beyond the prediction before blocking.
        spin: Duration,
    },
}

impl Wait {
    /// The policy called `name` on the command line, polling with `spin` where it polls.
    pub fn parse(name: &str, spin: Duration) -> Option<Wait> {
        match name {
            "poll" => Some(Wait::Poll { spin }),
            "spin" => Some(Wait::Spin { spin }),
            _ => None,
        }
    }

    /// The polling budget beyond the prediction.
    pub fn spin(self) -> Duration {
        match self {
            Wait::Poll { spin } | Wait::Spin { spin } => spin,
        }
    }

    /// The name used on the command line (`--wait`).
    pub fn name(self) -> &'static str {
        match self {
            Wait::Poll { .. } => "poll",
            Wait::Spin { .. } => "spin",
        }
    }
}

/// When the next message on an inbox is due, from its sender's cadence: the last message's send
/// stamp plus the shortest of the last few intervals between stamps. Coupled solvers send once
/// per coupling step, each step taking nearly the same time, so the interval is steady; the
/// shortest of the last few keeps one long step (an output step, a slow start) from making the
/// waiter sleep through the next message. Timed from the sender's stamps rather than from the
/// start of the wait, so a wait that begins late (its own command came late) does not sleep
/// too long, and a message received late does not shorten the prediction.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Cadence {
    pub(super) recent: [Duration; 3],
    pub(super) next_slot: usize,
    /// Send stamp of the last message (0 before the first).
    pub(super) last_sent_ns: u64,
}

impl Cadence {
    /// The predicted interval between messages (zero until three intervals are known).
    pub(super) fn interval(&self) -> Duration {
        self.recent.iter().copied().min().unwrap_or_default()
    }

    /// The cadence after a message stamped `sent_ns`.
    pub(super) fn after(mut self, sent_ns: u64) -> Cadence {
        if self.last_sent_ns != 0 {
            self.recent[self.next_slot] =
                Duration::from_nanos(sent_ns.saturating_sub(self.last_sent_ns));
            self.next_slot = (self.next_slot + 1) % self.recent.len();
        }
        self.last_sent_ns = sent_ns;
        self
    }

    /// How a wait starting at wall-clock `now_ns` goes.
    pub(super) fn plan(&self, how: Wait, late: bool, now_ns: u64) -> Schedule {
        let interval = self.interval();
        let since = Duration::from_nanos(now_ns.saturating_sub(self.last_sent_ns));
        let poll_end = interval.mul_f64(POLL_SHARE) + how.spin();
        let nap_end = if late {
            interval.mul_f64(LATE_SHARE)
        } else {
            match how {
                Wait::Poll { .. } => interval.mul_f64(NAP_SHARE).saturating_sub(WAKE_MARGIN),
                Wait::Spin { .. } => Duration::ZERO,
            }
        };
        // A sleep lasts at least the timer slack and a wake-up: not worth it for less.
        let worth = |d: Duration| if d < WAKE_MARGIN { Duration::ZERO } else { d };
        Schedule {
            nap: worth(nap_end.saturating_sub(since)),
            poll_until: poll_end.max(nap_end).saturating_sub(since).max(how.spin()),
            // A late reply is not polled for but looked at again every quarter interval: a
            // poller would compete with the participant taking the same reply as its input.
            between_polls: if late {
                worth(interval.mul_f64(LATE_SHARE - 1.0))
            } else {
                Duration::ZERO
            },
        }
    }
}

/// How one wait goes, from its start: a nap, then polling (sleeping `between_polls` between
/// looks, or yielding the core if that is zero), then blocking on the event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Schedule {
    pub(super) nap: Duration,
    pub(super) poll_until: Duration,
    pub(super) between_polls: Duration,
}
