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

/// A domain of its own for a test, with the secret `secret`.
fn test_domain(secret: u32) -> Domain {
    Domain {
        secret,
        ..Domain::unique()
    }
}

#[test]
fn a_stray_process_cannot_join_or_inject_and_the_files_are_the_users_only() {
    use crate::client::Link;
    use crate::wire::{Header, Kind};
    use std::os::unix::fs::PermissionsExt;
    let domain = test_domain(0x5ec2_e7a1);
    let wait = Wait::Poll {
        spin: Duration::from_micros(30),
    };
    let mut link = IpcLink::create(&domain, "beam", wait, Box::new(|| Ok(()))).unwrap();
    // Every file of the run is for its user only.
    let files = domain.leftovers();
    assert!(!files.is_empty());
    for f in &files {
        let mode = std::fs::metadata(f).unwrap().permissions().mode();
        assert_eq!(mode & 0o077, 0, "{}: mode {mode:o}", f.display());
    }
    // A stray of the same user, in the run's domain but without its secret, takes the place of
    // the participant (it connects before the real one would) and answers the handshake.
    let stray_domain = Domain {
        secret: 0,
        ..domain.clone()
    };
    let stray_node = node(&stray_domain, "stray").unwrap();
    let stray_services = services(&stray_node, "beam", false).unwrap();
    let stray = Ports::new(&stray_services, false, stray_domain.secret).unwrap();
    // It cannot publish commands: the coordinator holds the only publisher.
    assert!(
        stray_services.command.publisher_builder().create().is_err(),
        "a second command publisher"
    );
    link.send(&Header::new(Kind::Handshake), &[]).unwrap();
    let mut forged = Header::new(Kind::Ok);
    forged.seq = 1;
    forged.arg = u64::from(crate::wire::PROTOCOL_VERSION);
    stray.publish(0, |h, _| *h = forged).unwrap();
    let (mut h, mut data) = (Header::default(), Vec::new());
    let e = link.receive(&mut h, &mut data).unwrap_err().to_string();
    assert!(
        e.contains(
            "a message on `gleb/beam/reply` without the run's secret (kind 100, seq 1): refused"
        ),
        "{e}"
    );
    drop(stray);
    drop(stray_services);
    drop(stray_node);
    drop(link);
    domain.remove_leftovers();

    // A participant refuses commands from a publisher without the secret.
    let domain = test_domain(0x0bad_cafe);
    let node_p = node(&domain, "participant-dem").unwrap();
    let stray_node = node(
        &Domain {
            secret: 7,
            ..domain.clone()
        },
        "stray-coordinator",
    )
    .unwrap();
    let stray_services = services(&stray_node, "dem", true).unwrap();
    let stray = Ports::new(&stray_services, true, 7).unwrap();
    let own = services(&node_p, "dem", false).unwrap();
    let participant = Ports::new(&own, false, domain.secret).unwrap();
    stray
        .publish(0, |h, _| *h = Header::new(Kind::Terminate))
        .unwrap();
    let e = participant
        .inbox
        .wait(wait, false, || Ok(()))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("a message on `gleb/dem/command` without the run's secret (kind 8"),
        "{e}"
    );
    drop((participant, own, stray, stray_services, stray_node, node_p));
    domain.remove_leftovers();
    assert!(domain.leftovers().is_empty());
}

#[test]
fn a_participant_without_the_runs_secret_does_not_start() {
    // SAFETY of the test: this test binary's other tests do not read this variable.
    let e = Domain::of_participant("gleb_x_").map(|_| ());
    if std::env::var(RUN_SECRET_ENV).is_err() {
        let e = e.unwrap_err();
        assert!(e.contains("GLEB_RUN_SECRET is not set"), "{e}");
    }
}

#[test]
fn the_files_of_a_dead_run_are_removed_and_a_live_runs_kept() {
    // A pid that is gone: a child that has exited and was reaped.
    let mut c = std::process::Command::new("true").spawn().unwrap();
    c.wait().unwrap();
    let dead = c.id();
    let stale = std::path::PathBuf::from(format!(
        "/dev/shm/gleb_{dead}_abc_0_9204dd_node.0_10_0.global_mgmt"
    ));
    std::fs::write(&stale, [0u8; 16]).unwrap();
    let live = test_domain(1);
    let own = std::path::PathBuf::from(format!("/dev/shm/{}test.global_mgmt", live.prefix));
    std::fs::write(&own, [0u8; 16]).unwrap();
    assert!(remove_dead_runs() >= 1);
    assert!(!stale.exists(), "the dead run's file is left");
    assert!(own.exists(), "a live run's file was removed");
    std::fs::remove_file(own).unwrap();
}
