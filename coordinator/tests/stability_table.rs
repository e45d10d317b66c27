//! `coordinator stability` on the solver dummies with a layer 50 times the plate's mass on a
//! stiff contact: every staggered scheme is stopped by the guard (exit 3), the implicit scheme
//! with each acceleration ends stable, and the table says so; a bad scheme is refused (exit 2)
//! before anything runs.

use std::process::Command;

fn coordinator(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args(args)
        .output()
        .expect("coordinator runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_table_stops_the_staggered_schemes_and_keeps_the_implicit_ones() {
    let dir = std::env::temp_dir().join(format!("gleb-stability-table-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let heavy = [
        "--set",
        "dummy.layer_mass=50.0",
        "--set",
        "dummy.contact_stiffness=1e8",
        "--set",
        "duration=0.05",
    ];
    let mut args = vec!["stability", "dummy-oscillator", "--out", d];
    args.extend(heavy);
    let (status, err) = coordinator(&args);
    assert_eq!(status, Some(0), "{err}");
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stability.json")).unwrap())
            .unwrap();
    let cases = table["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 6);
    for c in cases {
        let scheme = c["scheme"].as_str().unwrap();
        if scheme.starts_with("implicit") {
            assert_eq!(c["exit"], "0", "{c}");
            assert_eq!(c["verdict"], "stable", "{c}");
            assert!(c["iterations_per_step"].as_f64().unwrap() >= 1.0, "{c}");
        } else {
            assert_eq!(c["exit"], "3", "{c}");
            assert_eq!(c["first_violation"], "interface-energy", "{c}");
        }
    }
    let md = std::fs::read_to_string(dir.join("stability.md")).unwrap();
    assert!(md.contains("without the verdict `stable`: none"), "{md}");
    // The picture: every scheme across, the stopped runs named by their violation.
    assert!(md.contains("plots/stability.png"), "{md}");
    let svg = std::fs::read_to_string(dir.join("plots/stability.svg")).unwrap();
    for text in [
        "serial-dem-first",
        "implicit-aitken",
        "interface-energy at",
        "it/step",
        "stopped by the guard",
    ] {
        assert!(svg.contains(text), "{text} missing from the picture");
    }
    assert_eq!(
        &std::fs::read(dir.join("plots/stability.png")).unwrap()[..4],
        b"\x89PNG"
    );
    let (status, err) = coordinator(&[
        "stability",
        "dummy-oscillator",
        "--scheme",
        "implicit:newton",
        "--out",
        d,
    ]);
    assert_eq!(status, Some(2), "{err}");
    assert!(err.contains("implicit:newton"), "{err}");
}
