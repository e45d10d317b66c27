//! The command line: built-in scenes, JSON output, and scene-file errors that name the field.

use std::process::{Command, Output};

fn fem(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fem-solver"))
        .args(args)
        .output()
        .expect("run fem-solver")
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

const STRIP: &str = fem_solver::scenes::REFERENCE_STRIP;

/// Write `text` to a fresh file and run `solve` on it.
fn solve_text(name: &str, text: &str) -> Output {
    let dir = std::env::temp_dir().join(format!("fem-solver-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    fem(&["solve", path.to_str().unwrap()])
}

/// Stderr of a failed run, which must exit non-zero.
fn failure(out: &Output) -> String {
    assert!(
        !out.status.success(),
        "expected failure, got {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn scenes_lists_the_builtin_free_vibration() {
    let out = fem(&["scenes"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("cc-free-vibration"));
}

/// The static point-load scene prints PL^3/192EI = 8.2671958e-4 m (nodally exact, 1e-9).
#[test]
fn builtin_static_prints_the_closed_form() {
    for args in [
        &["builtin", "cc-static-point"][..],
        &["solve", "--builtin", "cc-static-point"],
    ] {
        let v = json(&fem(args));
        assert_eq!(v["analysis"], "static");
        let w = v["max_abs_w"].as_f64().unwrap();
        assert!((w - 10.0 * 0.125 / (192.0 * 7.875)).abs() < 1e-9 * w, "{w}");
        assert_eq!(v["probes"][1]["x"], 0.25);
    }
}

#[test]
fn builtin_free_vibration_prints_a_history() {
    let v = json(&fem(&["builtin", "cc-free-vibration"]));
    assert_eq!(v["analysis"], "transient");
    let t = v["t"].as_array().unwrap();
    let w = v["probes"][0]["w"].as_array().unwrap();
    assert_eq!(t.len(), 201, "0.08 s at 0.4 ms plus t = 0");
    assert_eq!(w.len(), t.len());
    assert!((w[0].as_f64().unwrap() - 8.2671958e-4).abs() < 1e-10);
}

#[test]
fn modal_prints_frequencies() {
    let v = json(&fem(&["builtin", "cc-modal"]));
    let f: Vec<f64> = v["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(f.len(), 5);
    assert!((f[0] - 62.806943).abs() < 1e-3, "{f:?}");
}

#[test]
fn a_misspelt_key_is_named() {
    let text = STRIP.replace("thickness", "thicknes") + "[analysis]\nkind = \"static\"\n";
    let err = failure(&solve_text("typo.toml", &text));
    assert!(err.contains("thicknes"), "{err}");
    let text = format!(
        "{STRIP}[[beam.loads]]\nkind = \"point\"\nx = 0.1\nfyy = 1.0\n[analysis]\nkind = \"static\"\n"
    );
    let err = failure(&solve_text("typo-load.toml", &text));
    assert!(err.contains("fyy"), "{err}");
}

#[test]
fn an_impossible_value_names_the_field_and_the_reason() {
    let text = STRIP.replace("thickness = 0.003", "thickness = -0.003")
        + "[analysis]\nkind = \"static\"\n";
    let err = failure(&solve_text("negative.toml", &text));
    assert!(
        err.contains("beam.thickness") && err.contains("positive"),
        "{err}"
    );
    let text = format!(
        "{STRIP}[[beam.loads]]\nkind = \"point\"\nx = 0.7\nfy = 1.0\n[analysis]\nkind = \"static\"\n"
    );
    let err = failure(&solve_text("outside.toml", &text));
    assert!(
        err.contains("beam.loads[0].x") && err.contains("0.5"),
        "{err}"
    );
    let text = format!("{STRIP}[analysis]\nkind = \"transient\"\nduration = 0.01\n");
    let err = failure(&solve_text("no-dt.toml", &text));
    assert!(err.contains("analysis.dt"), "{err}");
    let text = format!("{STRIP}[analysis]\nkind = \"static\"\nmodes = 3\n");
    let err = failure(&solve_text("misplaced.toml", &text));
    assert!(
        err.contains("analysis.modes") && err.contains("modal"),
        "{err}"
    );
}

#[test]
fn a_mechanism_is_refused_with_advice() {
    let text = STRIP.replace("[\"clamped\", \"clamped\"]", "[\"free\", \"free\"]")
        + "[analysis]\nkind = \"static\"\n";
    let err = failure(&solve_text("mechanism.toml", &text));
    assert!(
        err.contains("rigid-body") && err.contains("beam.ends"),
        "{err}"
    );
}

#[test]
fn central_differences_above_the_limit_are_refused_with_the_limit() {
    let text = format!(
        "{STRIP}[analysis]\nkind = \"transient\"\nduration = 1e-4\ndt = 2e-6\nscheme = \"central-difference\"\n"
    );
    let err = failure(&solve_text("cd.toml", &text));
    assert!(
        err.contains("critical step") && err.contains("1.415"),
        "{err}"
    );
    let ok = solve_text("cd-ok.toml", &text.replace("dt = 2e-6", "dt = 1.4e-6"));
    assert_eq!(json(&ok)["scheme"], "central-difference");
}

#[test]
fn an_unknown_builtin_lists_the_names() {
    let err = failure(&fem(&["builtin", "nope"]));
    assert!(err.contains("cc-free-vibration"), "{err}");
}
