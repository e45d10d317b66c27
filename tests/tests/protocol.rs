//! The protocol's negotiation: a participant that cannot take routed inputs (no routes
//! capability in its handshake) is routed through the coordinator, with the same bits, and the
//! summary says so.

use coordinator::Mode;
use gleb_tests::{Series, run_scene, temp_dir};

fn bits(s: &Series) -> Vec<Vec<u64>> {
    s.rows
        .iter()
        .map(|r| r.iter().map(|v| v.to_bits()).collect())
        .collect()
}

#[test]
fn a_participant_that_cannot_route_is_routed_through_the_coordinator_with_the_same_bits() {
    for scheme in ["serial-dem-first", "parallel"] {
        let sets = |routes: bool| {
            vec![
                "duration=0.02".to_string(),
                format!("coupling.scheme=\"{scheme}\""),
                "coupling.routing=\"direct\"".to_string(),
                format!("dummy.routes={routes}"),
            ]
        };
        let direct = temp_dir(&format!("proto-direct-{scheme}"));
        let s = run_scene(
            "dummy-oscillator",
            Mode::Coupled,
            &direct,
            &sets(true),
            None,
        );
        assert_eq!(s["routing"], "direct", "{scheme}");
        assert!(s["routing_fallback"].is_null(), "{scheme}: {s}");

        let fallback = temp_dir(&format!("proto-fallback-{scheme}"));
        let s = run_scene(
            "dummy-oscillator",
            Mode::Coupled,
            &fallback,
            &sets(false),
            None,
        );
        assert_eq!(s["routing"], "coordinator", "{scheme}");
        let why = s["routing_fallback"]
            .as_str()
            .expect("the summary says why");
        assert!(
            why.contains("beam (dummy-beam)") && why.contains("cannot take routed inputs"),
            "{why}"
        );

        let (a, b) = (Series::read(&direct), Series::read(&fallback));
        assert_eq!(a.columns, b.columns);
        assert!(!a.rows.is_empty());
        assert!(
            bits(&a) == bits(&b),
            "{scheme}: routed and unrouted runs differ"
        );
    }
}
