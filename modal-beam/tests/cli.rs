//! The executable: `modes` prints the closed-form frequencies; `participant` refuses a bad
//! scene with exit status 2 and the key on stderr, before opening any service (protocol.md,
//! section 1).

mod common;

use std::process::Command;

use common::*;
use modal_beam::End;

fn write_scene(name: &str, text: &str) -> std::path::PathBuf {
    let path =
        std::env::temp_dir().join(format!("modal-beam-cli-{}-{name}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn modes_prints_the_frequencies() {
    let path = write_scene("modes", &scene([End::Clamped, End::Free], 3, ""));
    let out = Command::new(env!("CARGO_BIN_EXE_modal-beam"))
        .arg("modes")
        .arg(&path)
        .arg("2")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f: Vec<f64> = json["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want = 1.875104068711961_f64.powi(2) / (LENGTH * LENGTH) * (ei() / mu()).sqrt()
        / std::f64::consts::TAU;
    assert_eq!(f.len(), 2);
    assert!((f[0] - want).abs() < 1e-12 * want, "{f:?} vs {want}");
    std::fs::remove_file(path).unwrap();
}

#[test]
fn participant_refuses_a_bad_scene_with_status_2_naming_the_key() {
    let path = write_scene(
        "bad",
        &scene([End::Clamped, End::Clamped], 3, "colour = \"red\""),
    );
    let out = Command::new(env!("CARGO_BIN_EXE_modal-beam"))
        .args(["participant", "--scene"])
        .arg(&path)
        .args([
            "--domain",
            "gleb_modal_cli_test_",
            "--name",
            "beam",
            "--out",
            "/tmp",
        ])
        // As the coordinator starts it: without the run's secret it would not start at all.
        .env("GLEB_RUN_SECRET", "0000abcd")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("beam.colour"), "{stderr}");
    std::fs::remove_file(path).unwrap();
}
