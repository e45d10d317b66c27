use std::time::Duration;

use super::*;

const MS: u64 = 1_000_000;

/// A cadence that has seen messages sent every `every_ms` ms, the last at `last_ms`.
fn steady(every_ms: u64, last_ms: u64) -> Cadence {
    (0..4).rev().fold(Cadence::default(), |c, k| {
        c.after((last_ms - k * every_ms) * MS)
    })
}

#[test]
fn one_long_interval_does_not_lengthen_the_next_nap() {
    let ms = Duration::from_millis;
    let mut c = Cadence::default();
    assert_eq!(
        c.interval(),
        Duration::ZERO,
        "no nap before anything is known"
    );
    c = steady(1, 100);
    assert_eq!(c.interval(), ms(1));
    // An output step or a slow start: the prediction stays with the usual interval.
    c = c.after(140 * MS);
    assert_eq!(c.interval(), ms(1));
    // A lasting change is followed once it fills the window.
    c = c.after(145 * MS).after(150 * MS).after(155 * MS);
    assert_eq!(c.interval(), ms(5));
}

/// The schedule of a wait: nap and polling end, both in us from its start, and the sleep
/// between polls.
fn schedule(nap: u64, poll_until: u64, between_polls: u64) -> Schedule {
    let us = Duration::from_micros;
    Schedule {
        nap: us(nap),
        poll_until: us(poll_until),
        between_polls: us(between_polls),
    }
}

#[test]
fn a_wait_is_timed_from_the_last_message_not_from_its_own_start() {
    let poll = Wait::Poll {
        spin: Duration::from_micros(30),
    };
    let c = steady(1, 100);
    // Started at once after the last message: nap 0.9 ms less the wake margin.
    assert_eq!(c.plan(poll, false, 100 * MS), schedule(800, 1530, 0));
    // Started 0.5 ms late (its command came late): the message is still due at 101 ms.
    assert_eq!(
        c.plan(poll, false, 100 * MS + MS / 2),
        schedule(300, 1030, 0)
    );
    // Started after the message was due: no nap, poll at least the spin budget.
    assert_eq!(c.plan(poll, false, 103 * MS), schedule(0, 30, 0));
    // Alone on a core: never a nap.
    let spin = Wait::Spin {
        spin: Duration::from_micros(30),
    };
    assert_eq!(c.plan(spin, false, 100 * MS), schedule(0, 1530, 0));
}

#[test]
fn a_late_wait_sleeps_past_the_due_time_unless_the_interval_is_short() {
    let poll = Wait::Poll {
        spin: Duration::from_micros(30),
    };
    // Wakes a quarter interval after the due time and looks again every quarter interval.
    assert_eq!(
        steady(1, 100).plan(poll, true, 100 * MS),
        schedule(1250, 1530, 250)
    );
    // Too short to sleep through (a sleep lasts the timer slack and a wake-up): polled.
    let fast = (0..4).fold(Cadence::default(), |c, k| c.after(1_000_000 + k * 20_000));
    assert_eq!(fast.plan(poll, true, 1_060_000), schedule(0, 60, 0));
}
