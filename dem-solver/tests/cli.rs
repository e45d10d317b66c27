//! The command line: the report's keys, and scene errors that name the field with a non-zero
//! exit.

use std::path::PathBuf;
use std::process::Command;

const SCENE: &str = r#"
depth = 0.01                  # m
gravity = [0.0, -9.81]        # m/s^2
duration = 1e-3               # s
dt = 1e-7                     # s
[contact]
law = "linear"
normal_stiffness = 1e6
restitution = 0.9
friction = 0.3
tangential_stiffness_ratio = 0.8
rolling_friction = 0.0
[[particles]]
x = 0.0
y = 0.0015
radius = 0.001
density = 2650.0
vx = 0.0
vy = -1.0
omega = 0.0
[[walls]]
from = [-1.0, 0.0]
to = [1.0, 0.0]
"#;

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dem-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dem-solver"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn run_prints_the_documented_keys() {
    let p = write("drop.toml", SCENE);
    let (code, out, err) = run(&["run", p.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["time"].as_f64().unwrap() - 1e-3).abs() < 1e-12);
    let p0 = &v["particles"][0];
    for k in ["x", "y", "vx", "vy", "omega"] {
        assert!(p0[k].is_number(), "particles[0].{k}");
    }
    let c = &v["contacts_completed"][0];
    assert_eq!(c["bodies"][0], "disk:0");
    assert_eq!(c["bodies"][1], "wall:0");
    for k in ["start", "end", "max_overlap", "max_normal_force"] {
        assert!(c[k].is_number(), "contacts_completed[0].{k}");
    }
    for k in ["kinetic", "stored", "dissipated", "gravity_work"] {
        assert!(v["energy"][k].is_number(), "energy.{k}");
    }
    // The disk rebounds at e = 0.9 (gravity's 1e-3 s changes it by 1e-2 m/s at most).
    let vy = p0["vy"].as_f64().unwrap();
    assert!((vy - 0.9).abs() < 1e-2, "vy {vy}");
}

#[test]
fn malformed_scenes_name_the_field_and_exit_non_zero() {
    let cases = [
        (
            SCENE.replace("radius = 0.001", "radius = -0.001"),
            "particles[0].radius",
        ),
        (SCENE.replace("dt = 1e-7", "dt = 1e-4"), "`dt`"),
        (
            SCENE.replace("restitution = 0.9", "restitution = 1.5"),
            "contact.restitution",
        ),
        (
            SCENE.replace("friction = 0.3\n", "friction = 0.3\nfriktion = 1\n"),
            "friktion",
        ),
        (
            SCENE.to_string()
                + "[[particles]]\nx = 0.0005\ny = 0.0015\nradius = 0.001\ndensity = 2650.0\n",
            "particles[1]",
        ),
    ];
    for (k, (text, field)) in cases.iter().enumerate() {
        let p = write(&format!("bad{k}.toml"), text);
        let (code, out, err) = run(&["run", p.to_str().unwrap()]);
        assert_ne!(code, 0, "case {k} accepted");
        assert!(out.is_empty());
        assert!(
            err.contains(field),
            "case {k}: `{err}` does not name {field}"
        );
    }
    // The step message gives the numbers.
    let p = write("fast.toml", &SCENE.replace("dt = 1e-7", "dt = 1e-4"));
    let (_, _, err) = run(&["run", p.to_str().unwrap()]);
    assert!(
        err.contains("stability limit") && err.contains("omega_max"),
        "{err}"
    );
}

#[test]
fn a_converted_lammps_bed_runs() {
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/data/settled_1k.data");
    let (code, toml, err) = run(&["convert-lammps", data, "--steps", "20"]);
    assert_eq!(code, 0, "{err}");
    let p = write("bed.toml", &toml);
    let (code, out, err) = run(&["run", p.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["particles"].as_array().unwrap().len(), 1000);
    // The walls carry the bed's weight (sum of pi r^2, g = 1). LAMMPS data files hold no
    // contact history, so the tangential springs reload from zero at the start and the bottom
    // row slides a little while they do: within 5 % over these 20 steps.
    let weight: f64 = v["particles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| std::f64::consts::PI * p["radius"].as_f64().unwrap().powi(2))
        .sum();
    let carried: f64 = v["walls"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| -w["fy_mean"].as_f64().unwrap())
        .sum();
    assert!(
        (carried - weight).abs() < 0.05 * weight,
        "walls carry {carried} of {weight}"
    );
    let balance = v["energy"]["balance_error"].as_f64().unwrap();
    let stored = v["energy"]["stored"].as_f64().unwrap();
    assert!(
        balance.abs() < 1e-3 * stored,
        "balance {balance} of {stored}"
    );
}
