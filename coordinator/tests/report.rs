//! The report and the sweep, on output folders made here: a free vibration, a quasi-static
//! push-up, a run that stopped early, and a real sweep of the dummy scene.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use coordinator::post::report::{ReportError, write_report};

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gleb-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) {
    let path = dir.join(name);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

const SCENE: &str = "duration = 1.0\n[coupling]\ndt = 1e-4\n[beam]\nlength = 0.3\nelements = 40\n";

/// Ringing of the beam at `f` Hz with damping ratio `zeta`, rows every `dt`; two walls hold a
/// share `wall_share` of a 10 N layer weight, the beam the rest (both pushed down by the disks).
fn free_vibration_csv(f: f64, zeta: f64, dt: f64, rows: usize, wall_share: f64) -> String {
    let mut s = String::from(
        "step,t,beam.w_mid,beam.kinetic_energy,beam.elastic_energy,dem.kinetic_energy,\
         dem.stored_energy,dem.wall0_fx,dem.wall0_fy,dem.wall1_fx,dem.wall1_fy,\
         impulse_to_beam_x,impulse_to_beam_y,impulse_from_dem_x,impulse_from_dem_y\n",
    );
    let wn = 2.0 * PI * f;
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    for i in 1..=rows {
        let t = i as f64 * dt;
        let w = -1e-4 + 2e-4 * (-zeta * wn * t).exp() * (wd * t).cos();
        let wall = -0.5 * 10.0 * wall_share; // the disks push the walls down
        let impulse = -10.0 * (1.0 - wall_share) * t;
        let _ = writeln!(
            s,
            "{i},{t},{w},{},{},{},{},1.0,{wall},-1.0,{wall},0,{impulse},0,{impulse}",
            1e-3 * (wd * t).sin().powi(2),
            1e-3 * (wd * t).cos().powi(2),
            1e-4,
            2e-4
        );
    }
    s
}

/// A frame of a 6 x 3 square packing of 5 mm disks on a flat beam: particle contacts between
/// neighbours, boundary contacts under the bottom row, wall contacts at both ends.
fn write_frame(dir: &Path, frame: u64, load: f64) {
    let r = 0.005;
    let mut particles = String::from("x,y,radius,vx,vy,omega\n");
    let mut contacts = String::from("x1,y1,x2,y2,normal_force,tangential_force,kind\n");
    let centre = |i: usize, j: usize| (r + 2.0 * r * i as f64, r + 2.0 * r * j as f64);
    for j in 0..3 {
        for i in 0..6 {
            let (x, y) = centre(i, j);
            let _ = writeln!(particles, "{x},{y},{r},0,0,0");
            let weight = load * (3 - j) as f64;
            if i + 1 < 6 {
                let (x2, y2) = centre(i + 1, j);
                let _ = writeln!(contacts, "{x},{y},{x2},{y2},{},0,particle", 0.2 * weight);
            }
            if j + 1 < 3 {
                let (x2, y2) = centre(i, j + 1);
                let _ = writeln!(contacts, "{x},{y},{x2},{y2},{weight},0.1,particle");
            }
            if j == 0 {
                let _ = writeln!(contacts, "{x},{y},{x},0,{},0,boundary", weight + load);
            }
        }
        let (x, y) = centre(0, j);
        let _ = writeln!(contacts, "{x},{y},0,{y},{},0,wall", 0.5 * load);
        let (x, y) = centre(5, j);
        let _ = writeln!(contacts, "{x},{y},0.06,{y},{},0,wall", 0.5 * load);
    }
    let beam: String = (0..=12)
        .map(|k| format!("{},0\n", k as f64 * 0.005))
        .fold("x,y\n".to_string(), |a, b| a + &b);
    write(
        dir,
        &format!("frames/dem_particles_{frame:06}.csv"),
        &particles,
    );
    write(
        dir,
        &format!("frames/dem_contacts_{frame:06}.csv"),
        &contacts,
    );
    write(dir, &format!("frames/beam_{frame:06}.csv"), &beam);
}

fn write_frames(dir: &Path, count: u64) {
    let mut index = String::from("frame,t\n");
    for k in 0..count {
        write_frame(dir, k, 1.0 + k as f64);
        let _ = writeln!(index, "{k},{}", k as f64 * 0.1);
    }
    write(dir, "frames/index.csv", &index);
}

fn summary(figures_scene: serde_json::Value) -> String {
    serde_json::json!({
        "mode": "monolithic",
        "scheme": "serial-dem-first",
        "scene": "synthetic test scene",
        "steps": 10000,
        "wall_time_s": 1.25,
        "figures": { "scene": figures_scene, "beam": null, "dem": null },
    })
    .to_string()
}

/// Every plot the report references exists, is non-empty, and the PNG ones are PNGs.
fn referenced_files(dir: &Path, report: &str) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for piece in report.split("](").skip(1) {
        let target = &piece[..piece.find(')').unwrap()];
        let path = dir.join(target);
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{target}: {e}"));
        assert!(bytes.len() > 1000, "{target} is only {} bytes", bytes.len());
        if target.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{target}");
        }
        files.push(path);
    }
    files
}

fn derived_value(report: &str, quantity: &str) -> f64 {
    let line = report
        .lines()
        .find(|l| l.starts_with(&format!("| {quantity} |")))
        .unwrap_or_else(|| panic!("no row `{quantity}` in\n{report}"));
    line.split('|').nth(2).unwrap().trim().parse().unwrap()
}

#[test]
fn a_free_vibration_report_shows_every_plot_and_the_fitted_frequency() {
    let dir = out_dir("free");
    write(&dir, "scene.toml", SCENE);
    write(
        &dir,
        "summary.json",
        &summary(
            serde_json::json!({ "mass_loaded_frequency_hz": 24.0, "layer_mass_kg": 10.0 / 9.81 }),
        ),
    );
    write(
        &dir,
        "timeseries.csv",
        &free_vibration_csv(25.0, 0.03, 1e-3, 1000, 0.3),
    );
    write_frames(&dir, 3);
    let path = write_report(&dir).unwrap();
    assert_eq!(path, dir.join("report.md"));
    let report = std::fs::read_to_string(&path).unwrap();
    let files = referenced_files(&dir, &report);
    for stem in [
        "w_mid",
        "w_mid_spectrum",
        "w_mid_spectrum_zoom",
        "energy_beam",
        "energy_dem",
        "wall_force_fraction",
        "force_chains_000000",
        "force_chains_000001",
        "force_chains_000002",
    ] {
        for ext in ["png", "svg"] {
            let want = dir.join("plots").join(format!("{stem}.{ext}"));
            assert!(
                files.contains(&want),
                "report.md does not show {}",
                want.display()
            );
        }
    }
    assert!(
        !report.contains("force_deflection"),
        "no load, no force-deflection plot"
    );
    // Scene parameters and summary figures are tabulated.
    assert!(report.contains("| beam.length | 0.30000 |"), "{report}");
    assert!(
        report.contains("| mass_loaded_frequency_hz | 24 |"),
        "{report}"
    );
    assert!(report.contains("| wall_time_s | 1.2500 |"), "{report}");
    // The analysis found the ringing: the fit is exact data, so to the table's digits.
    let f = derived_value(&report, "fitted natural frequency (Hz)");
    assert!((f - 25.0).abs() < 1e-3, "{f}");
    let zeta = derived_value(&report, "fitted damping ratio");
    assert!((zeta - 0.03).abs() < 1e-4, "{zeta}");
    let ratio = derived_value(&report, "fitted / mass-loaded prediction");
    assert!((ratio - 25.0 / 24.0).abs() < 1e-4, "{ratio}");
    // 30 % of the weight on the walls, by construction (3 N of 10 N).
    let share = derived_value(&report, "wall force fraction, mean over the second half");
    assert!((share - 0.3).abs() < 1e-6, "{share}");
    // The prediction is marked on the spectrum.
    let svg = std::fs::read_to_string(dir.join("plots/w_mid_spectrum.svg")).unwrap();
    assert!(
        svg.contains("mass-loaded beam 24.00 Hz"),
        "marker missing from the spectrum"
    );
    assert!(
        !report.contains("## Missing"),
        "nothing is missing:\n{report}"
    );
}

#[test]
fn a_quasi_static_report_gives_the_stiffness_against_the_bare_beam() {
    let dir = out_dir("static");
    write(&dir, "scene.toml", SCENE);
    write(
        &dir,
        "summary.json",
        &summary(serde_json::json!({ "bare_beam_stiffness_n_per_m": 2.0e5 })),
    );
    // Load to 30 N at 3e5 N/m, then unload along a stiffer 6e5 N/m branch.
    let mut csv = String::from("step,t,beam.load,beam.w_mid\n");
    let mut w_peak = 0.0;
    for i in 0..=60 {
        let (load, w) = if i <= 30 {
            let load = i as f64;
            w_peak = load / 3e5;
            (load, w_peak)
        } else {
            let load = (60 - i) as f64;
            (load, w_peak - (30.0 - load) / 6e5)
        };
        let _ = writeln!(csv, "{i},{},{load},{w}", i as f64 * 0.01);
    }
    write(&dir, "timeseries.csv", &csv);
    let report = std::fs::read_to_string(write_report(&dir).unwrap()).unwrap();
    referenced_files(&dir, &report);
    assert!(report.contains("plots/force_deflection.png"), "{report}");
    let loading = derived_value(&report, "loading secant stiffness (N/m)");
    let unloading = derived_value(&report, "unloading secant stiffness (N/m)");
    assert!(
        (loading - 3e5).abs() < 1.0 && (unloading - 6e5).abs() < 1.0,
        "{report}"
    );
    // The loop: 0.5 * 30 N * (1e-4 m - 5e-5 m) of work is not returned.
    let work = derived_value(&report, "net work of the load over the record (J)");
    assert!((work - 7.5e-4).abs() < 1e-9, "{work}");
    let svg = std::fs::read_to_string(dir.join("plots/force_deflection.svg")).unwrap();
    assert!(svg.contains("bare beam"), "no bare-beam line");
    // A quasi-static record gets no damped-sine fit.
    assert!(!report.contains("fitted natural frequency"), "{report}");
}

#[test]
fn a_run_that_stopped_early_still_gets_a_report_that_says_what_is_missing() {
    let dir = out_dir("partial");
    write(&dir, "scene.toml", SCENE);
    let mut csv = free_vibration_csv(25.0, 0.03, 1e-3, 300, 0.3);
    csv.push_str("301,0.301,-0.0001"); // the row being written when the run died
    write(&dir, "timeseries.csv", &csv);
    let report = std::fs::read_to_string(write_report(&dir).unwrap()).unwrap();
    referenced_files(&dir, &report);
    let missing = &report[report
        .find("## Missing or partial data")
        .expect("no missing list")..];
    assert!(missing.contains("no `summary.json`"), "{missing}");
    assert!(missing.contains("1 row(s) cut short"), "{missing}");
    assert!(missing.contains("no `frames/index.csv`"), "{missing}");
    assert!(report.contains("plots/w_mid.png") && report.contains("plots/energy_beam.png"));
    assert!(
        !report.contains("Figures of merit"),
        "no summary, no figures"
    );
    // Without the layer's weight the walls' share is taken of the walls' and beam's support.
    let share = derived_value(&report, "wall force fraction, mean over the second half");
    assert!((share - 0.3).abs() < 1e-6, "{share}");
    assert!(report.contains("weight unknown"), "{report}");
}

#[test]
fn a_missing_frame_file_is_reported_and_the_rest_drawn() {
    let dir = out_dir("frames");
    write(&dir, "scene.toml", SCENE);
    write_frames(&dir, 10);
    std::fs::remove_file(dir.join("frames/beam_000000.csv")).unwrap();
    let report = std::fs::read_to_string(write_report(&dir).unwrap()).unwrap();
    let pictures: Vec<PathBuf> = referenced_files(&dir, &report)
        .into_iter()
        .filter(|p| p.to_string_lossy().contains("force_chains") && p.extension().unwrap() == "png")
        .collect();
    // At most six pictures, evenly spaced over ten frames, the first and the last among them.
    assert_eq!(pictures.len(), 6, "{pictures:?}");
    assert!(pictures[0].ends_with("plots/force_chains_000000.png"));
    assert!(pictures[5].ends_with("plots/force_chains_000009.png"));
    assert!(report.contains("frame 0: no beam surface"), "{report}");
    assert!(report.contains("6 of 10 frames"), "{report}");
}

#[test]
fn a_folder_without_run_output_is_refused() {
    let dir = out_dir("empty");
    assert!(matches!(
        write_report(&dir),
        Err(ReportError::NotAnOutputFolder(_))
    ));
}

fn options(jobs: usize, mode: &str) -> coordinator::post::sweep::SweepOptions {
    coordinator::post::sweep::SweepOptions {
        jobs,
        mode: mode.into(),
        case_timeout: None,
    }
}

fn sweep_params() -> Vec<(String, Vec<String>)> {
    vec![
        ("coupling.dt".into(), vec!["1e-4".into(), "2e-4".into()]),
        (
            "coupling.scheme".into(),
            vec!["serial-dem-first".into(), "\"parallel\"".into()],
        ),
    ]
}

#[test]
fn a_sweep_runs_every_case_and_tabulates_them() {
    use coordinator::post::sweep::sweep;
    let out = out_dir("sweep");
    let exe = Path::new(env!("CARGO_BIN_EXE_coordinator"));
    let base = vec!["duration=0.1".to_string()];
    let table = sweep(
        exe,
        "dummy-oscillator",
        &sweep_params(),
        &base,
        &out,
        &options(2, "monolithic"),
    )
    .unwrap();
    assert_eq!(table, out.join("sweep.md"));
    // Each case ran with its own values (and the base override): the summaries say so.
    let expected = [
        ("1e-4", "serial-dem-first", 1000),
        ("1e-4", "parallel", 1000),
        ("2e-4", "serial-dem-first", 500),
        ("2e-4", "parallel", 500),
    ];
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "case,coupling.dt,coupling.scheme,status,wall_time_s,throughput"
    );
    assert_eq!(lines.len(), 5, "{csv}");
    for (line, (dt, scheme, steps)) in lines[1..].iter().zip(expected) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(&cells[1..4], &[dt, scheme, "ok"], "{line}");
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(cells[0]).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(summary["scheme"], scheme);
        assert_eq!(summary["steps"], steps);
        assert_eq!(summary["coupling_dt_s"], dt.parse::<f64>().unwrap());
        let wall = summary["wall_time_s"].as_f64().unwrap();
        assert_eq!(cells[4].parse::<f64>().unwrap(), wall);
        assert!((cells[5].parse::<f64>().unwrap() - 0.1 / wall).abs() < 1e-9 / wall);
    }
    let md = std::fs::read_to_string(&table).unwrap();
    assert!(
        md.contains("| case | coupling.dt | coupling.scheme | status | wall_time_s | throughput |"),
        "{md}"
    );
    assert_eq!(
        md.lines().filter(|l| l.contains("| ok |")).count(),
        4,
        "{md}"
    );
}

#[test]
fn a_failing_case_is_listed_and_the_others_still_run() {
    use coordinator::post::sweep::{SweepError, sweep};
    let out = out_dir("sweep-fail");
    let exe = Path::new(env!("CARGO_BIN_EXE_coordinator"));
    let params = vec![(
        "coupling.dt".to_string(),
        vec!["1e-4".into(), "-1.0".into()],
    )];
    let base = vec!["duration=0.05".to_string()];
    let err = sweep(
        exe,
        "dummy-oscillator",
        &params,
        &base,
        &out,
        &options(2, "monolithic"),
    )
    .unwrap_err();
    let SweepError::CasesFailed { table, failed } = err else {
        panic!("{err}")
    };
    assert_eq!(failed, vec!["case001_coupling.dt=-1.0".to_string()]);
    let md = std::fs::read_to_string(table).unwrap();
    let bad = md.lines().find(|l| l.contains("case001")).unwrap();
    assert!(
        bad.contains("failed: exited with status 2") && bad.contains("coupling.dt"),
        "{bad}"
    );
    assert!(
        md.lines()
            .any(|l| l.contains("case000") && l.contains("| ok |")),
        "{md}"
    );
    let log = std::fs::read_to_string(out.join("case001_coupling.dt=-1.0/run.log")).unwrap();
    assert!(log.contains("coupling.dt"), "{log}");
}

#[test]
fn the_speed_error_front_labels_every_drawable_point() {
    use coordinator::post::plot::{FrontPoint, SpeedErrorFront, speed_error_front};
    let dir = out_dir("front");
    let point = |label: &str, error: f64, throughput: f64| FrontPoint {
        label: label.into(),
        error,
        throughput,
    };
    let front = SpeedErrorFront {
        title: "Coupling schemes".into(),
        x_label: "frequency error (-)".into(),
        y_label: "simulated s per wall s".into(),
        points: vec![
            point("serial dt=1e-4", 2e-5, 0.8),
            point("serial dt=4e-4", 3e-4, 3.1),
            point("parallel dt=1e-4", 1e-4, 1.4),
            point("parallel dt=4e-4", 2e-3, 5.2),
            point("diverged", f64::NAN, 9.0),
        ],
        tolerance: Some(1e-3),
        marked: vec![
            ("serial dt=1e-4".into(), "as written".into()),
            ("parallel dt=1e-4".into(), "recommended".into()),
        ],
    };
    let files = speed_error_front(&front, &dir.join("front")).unwrap();
    assert_eq!(files, vec![dir.join("front.svg"), dir.join("front.png")]);
    let svg = std::fs::read_to_string(&files[0]).unwrap();
    for label in [
        "serial dt=1e-4",
        "parallel dt=4e-4",
        "Pareto front",
        "frequency error (-)",
        "tolerance 0.001",
        "as written",
        "recommended",
    ] {
        assert!(svg.contains(label), "{label} missing");
    }
    assert!(
        !svg.contains("diverged"),
        "a NaN error cannot sit on a log axis"
    );
    assert_eq!(&std::fs::read(&files[1]).unwrap()[..4], b"\x89PNG");
}

#[test]
fn the_report_of_a_real_run_finds_the_lower_mode_of_the_two_mass_oscillator() {
    use coordinator::{Mode, RunOptions, Scene, run};
    let dir = out_dir("dummy-run");
    let scene = Scene::load("dummy-oscillator", &[]).unwrap();
    let opts = RunOptions {
        mode: Mode::Monolithic,
        out: dir.clone(),
        progress: false,
        restart: None,
    };
    run(&scene, &opts).unwrap();
    let report = std::fs::read_to_string(write_report(&dir).unwrap()).unwrap();
    referenced_files(&dir, &report);
    // Plate M = 1 kg on K = 4e4 N/m, layer m = 0.5 kg on kc = 1e5 N/m: the roots of
    // (K + kc - M w^2)(kc - m w^2) = kc^2.
    let (big_m, k, m, kc) = (1.0f64, 4.0e4f64, 0.5f64, 1.0e5f64);
    let (a, b, c) = (big_m * m, -(big_m * kc + m * (k + kc)), k * kc);
    let lower = ((-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)).sqrt() / (2.0 * PI);
    let peak = derived_value(&report, "spectral peak of w_mid (Hz)");
    // 12.7 cycles of the lower mode plus the upper one at 89 Hz: the log-parabola and the fit
    // land within 5e-5 of the closed form; 0.1 % leaves room for the coupling's own error.
    assert!((peak / lower - 1.0).abs() < 1e-3, "{peak} vs {lower}");
    let fitted = derived_value(&report, "fitted natural frequency (Hz)");
    assert!((fitted / lower - 1.0).abs() < 1e-3, "{fitted} vs {lower}");
    // The dummies conserve energy: no damping to speak of.
    assert!(
        derived_value(&report, "fitted damping ratio").abs() < 1e-3,
        "{report}"
    );
}

/// A run through the free-vibration study's phases: settling to w = -1e-4 m (reached at 0.05 s,
/// held until 0.1 s), a
/// push-up ramp to +2e-4 m until the release at 0.2 s, then ringing at `f` about -1e-4 m.
fn study_csv(f: f64, zeta: f64, dt: f64, end: f64) -> String {
    let mut s = String::from("step,t,beam.w_mid,beam.load\n");
    let wn = 2.0 * PI * f;
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let rows = (end / dt).round() as usize;
    for i in 0..=rows {
        let t = i as f64 * dt;
        let (w, load) = if t <= 0.1 {
            (-1e-4 * (t / 0.05).min(1.0), 0.0)
        } else if t <= 0.2 {
            (-1e-4 + 3e-4 * (t - 0.1) / 0.1, 3.0 * (t - 0.1) / 0.1)
        } else {
            let tau = t - 0.2;
            (
                -1e-4 + 3e-4 * (-zeta * wn * tau).exp() * (wd * tau).cos(),
                0.0,
            )
        };
        let _ = writeln!(s, "{i},{t},{w},{load}");
    }
    s
}

#[test]
fn a_free_vibration_study_is_fitted_after_the_release_only() {
    let dir = out_dir("study-free");
    let scene = format!(
        "{SCENE}[study]\nkind = \"free-vibration\"\nsettle_time = 0.1\nrelease_time = 0.2\n"
    );
    write(&dir, "scene.toml", &scene);
    write(&dir, "timeseries.csv", &study_csv(40.0, 0.02, 5e-4, 0.7));
    let report = std::fs::read_to_string(write_report(&dir).unwrap()).unwrap();
    referenced_files(&dir, &report);
    // The settling and the ramp would spoil a fit of the whole record; after the release the
    // record is an exact damped sine.
    let f = derived_value(&report, "fitted natural frequency (Hz)");
    assert!((f - 40.0).abs() < 1e-3, "{f}\n{report}");
    let zeta = derived_value(&report, "fitted damping ratio");
    assert!((zeta - 0.02).abs() < 1e-5, "{zeta}");
    assert!(
        report.contains("from t = 0.2015 s (after the release)"),
        "{report}"
    );
    assert!(
        !report.contains("force_deflection"),
        "a free vibration is not a push-up"
    );
    let history = std::fs::read_to_string(dir.join("plots/w_mid.svg")).unwrap();
    assert!(history.contains("released, 0.2000 s"), "no release marker");
}

#[test]
fn a_free_vibration_that_ends_at_the_release_says_so() {
    let dir = out_dir("study-short");
    let scene = format!(
        "{SCENE}[study]\nkind = \"free-vibration\"\nsettle_time = 0.1\nrelease_time = 0.2\n"
    );
    write(&dir, "scene.toml", &scene);
    write(&dir, "timeseries.csv", &study_csv(40.0, 0.02, 5e-4, 0.203));
    let report = std::fs::read_to_string(write_report(&dir).unwrap()).unwrap();
    assert!(
        report.contains("uniformly spaced rows after the release: no spectrum or fit"),
        "{report}"
    );
    assert!(
        report.contains("plots/w_mid.png"),
        "the history is still shown"
    );
}

#[test]
fn a_bending_study_measures_the_push_from_the_settled_state() {
    let dir = out_dir("study-bending");
    write(
        &dir,
        "scene.toml",
        &format!("{SCENE}[study]\nkind = \"bending\"\nsettle_time = 0.1\n"),
    );
    // The record stops at the end of the ramp: 3 N over 3e-4 m from the settled -1e-4 m, 1e4 N/m.
    // The settling rows (w from 0 to -1e-4 m at zero force) would tilt the line if they were
    // included; only the rows after the settling count.
    let csv: String = study_csv(40.0, 0.02, 5e-4, 0.2);
    write(&dir, "timeseries.csv", &csv);
    let report = std::fs::read_to_string(write_report(&dir).unwrap()).unwrap();
    referenced_files(&dir, &report);
    assert!(report.contains("plots/force_deflection.png"), "{report}");
    let settled = derived_value(&report, "settled midspan deflection (m)");
    assert!((settled + 1e-4).abs() < 1e-12, "{settled}");
    let k = derived_value(
        &report,
        "bending stiffness, line fit of load vs w_mid (N/m)",
    );
    assert!((k - 1e4).abs() < 1e-3, "{k}");
    assert!(
        !report.contains("fitted natural frequency"),
        "a push-up is not fitted as ringing"
    );
}

#[test]
fn a_sweep_runs_at_most_jobs_cases_at_once() {
    use std::os::unix::fs::PermissionsExt;
    // A stand-in executable that logs when it starts and ends, holds on for 0.3 s, and writes a
    // summary with a study figure, as a run would.
    let out = out_dir("sweep-jobs");
    let log = out.join("events.log");
    let exe = out.join("fake-coordinator");
    let script = format!(
        "#!/bin/bash\nwhile [ $# -gt 0 ]; do [ \"$1\" = --out ] && dir=$2; shift; done\n\
         echo \"$(date +%s%N) +1\" >> {log}\nsleep 0.3\nmkdir -p \"$dir\"\n\
         echo '{{\"wall_time_s\": 0.3, \"duration_s\": 0.6, \"figures\": {{\"scene\": \
         {{\"frequency_error\": 0.01, \"study\": \"free-vibration\"}}}}}}' > \"$dir/summary.json\"\n\
         echo \"$(date +%s%N) -1\" >> {log}\n",
        log = log.display()
    );
    std::fs::write(&exe, script).unwrap();
    std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).unwrap();
    let params = vec![(
        "coupling.dt".to_string(),
        (1..=5).map(|i| format!("{i}e-4")).collect(),
    )];
    let table =
        coordinator::post::sweep::sweep(&exe, "any", &params, &[], &out, &options(2, "coupled"))
            .unwrap();
    let mut events: Vec<(u128, i32)> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(|l| {
            let (t, d) = l.split_once(' ').unwrap();
            (t.parse().unwrap(), d.parse().unwrap())
        })
        .collect();
    events.sort();
    let (mut running, mut most) = (0, 0);
    for (_, d) in &events {
        running += d;
        most = most.max(running);
    }
    assert_eq!(events.len(), 10, "every case started and ended once");
    assert_eq!(most, 2, "two at a time, and never more");
    // The numeric study figure is tabulated, the text one is not, and an error figure gets a
    // speed-against-error plot.
    let md = std::fs::read_to_string(&table).unwrap();
    assert!(md.contains("| figures.scene.frequency_error |"), "{md}");
    assert!(!md.contains("figures.scene.study"), "{md}");
    assert!(md.contains("plots/front_frequency_error.png"), "{md}");
    assert!(out.join("plots/front_frequency_error.svg").is_file());
}

#[test]
fn a_case_past_its_time_is_stopped_and_the_sweep_goes_on() {
    use coordinator::post::sweep::{SweepError, SweepOptions, sweep};
    // Real coupled runs of the dummies: the long case is interrupted as by Ctrl-C, so it must
    // stop its participants and leave nothing behind; the short one completes.
    let out = out_dir("sweep-timeout");
    let exe = Path::new(env!("CARGO_BIN_EXE_coordinator"));
    let params = vec![("duration".to_string(), vec!["0.05".into(), "1000.0".into()])];
    let opts = SweepOptions {
        jobs: 1,
        mode: "coupled".into(),
        case_timeout: Some(std::time::Duration::from_secs(3)),
    };
    let started = std::time::Instant::now();
    // Over 1000 s the staggered exchange drains the dummies' energy (at 10.9 s the interface has
    // taken as much as the system was given) and the stability guard would stop the case
    // itself; this test is about the time limit, so the guard only records.
    let sets = ["guard.enabled=false".to_string()];
    let err = sweep(exe, "dummy-oscillator", &params, &sets, &out, &opts).unwrap_err();
    let SweepError::CasesFailed { table, failed } = err else {
        panic!("expected a failed case, got {err:?}")
    };
    assert_eq!(failed.len(), 1, "{failed:?}");
    assert!(failed[0].contains("1000"), "{failed:?}");
    assert!(
        started.elapsed() < std::time::Duration::from_secs(60),
        "the long case was stopped"
    );
    let md = std::fs::read_to_string(&table).unwrap();
    assert!(md.contains("timed out after 3s"), "{md}");
    // The interrupted run wrote what it had and stopped its participants.
    let log = std::fs::read_to_string(out.join(&failed[0]).join("run.log")).unwrap();
    assert!(log.contains("interrupted"), "{log}");
    let leftover = std::process::Command::new("pgrep")
        .args([
            "-f",
            &format!("{}.*participant", out.join(&failed[0]).display()),
        ])
        .output()
        .unwrap();
    assert!(
        leftover.stdout.is_empty(),
        "participants left running: {}",
        String::from_utf8_lossy(&leftover.stdout)
    );
}

#[test]
fn report_refigure_works_the_figures_out_again_from_the_run() {
    let dir = out_dir("refigure");
    let exe = env!("CARGO_BIN_EXE_coordinator");
    let run = std::process::Command::new(exe)
        .args([
            "run",
            "gleb-settle",
            "--quiet",
            "--mode",
            "monolithic",
            "--out",
        ])
        .arg(&dir)
        .args(["--set", "duration=0.02", "--set", "study.settle_time=0.02"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary = dir.join("summary.json");
    let figure = |p: &Path| -> serde_json::Value {
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        s["figures"]["scene"]["static_deflection_m"].clone()
    };
    let measured = figure(&summary);
    assert!(measured.as_f64().is_some(), "{measured}");
    // An analysis of another version: the report alone keeps it, --refigure replaces it.
    let text = std::fs::read_to_string(&summary).unwrap();
    let stale = text.replacen(&measured.to_string(), "1.0", 1);
    assert_ne!(stale, text);
    std::fs::write(&summary, &stale).unwrap();
    let report = |extra: &[&str]| {
        let o = std::process::Command::new(exe)
            .arg("report")
            .arg(&dir)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    report(&[]);
    assert_eq!(figure(&summary), serde_json::json!(1.0));
    report(&["--refigure"]);
    assert_eq!(
        figure(&summary),
        measured,
        "the same analysis gives the same bits"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A push-up's report draws the settled network above the peak's on one scale and the arch
/// index over the load cycle; the frames are chosen by the settling's end and the summary's peak
/// time.
#[test]
fn a_push_up_report_sets_the_settled_network_against_the_peak_and_follows_the_load_cycle() {
    let dir = out_dir("push-up-pictures");
    write(
        &dir,
        "scene.toml",
        &format!("{SCENE}[study]\nkind = \"bending\"\nsettle_time = 0.25\n"),
    );
    write(
        &dir,
        "summary.json",
        &summary(serde_json::json!({
            "arch_index_peak_time_s": 0.52,
            "arch_index_settled": 0.02,
            "arch_index_peak": -0.05,
        })),
    );
    // Load up from 0.3 s to its peak at 0.5 s, down to 0 at 0.9 s.
    let mut csv = String::from("step,t,beam.w_mid,beam.load\n");
    for i in 0..=100 {
        let t = i as f64 * 0.01;
        let load = if t < 0.3 {
            0.0
        } else if t <= 0.5 {
            (t - 0.3) / 0.2
        } else {
            (1.0 - (t - 0.5) / 0.4).max(0.0)
        };
        let _ = writeln!(csv, "{i},{t},{},{load}", -1e-4 + 1e-4 * load);
    }
    write(&dir, "timeseries.csv", &csv);
    write_frames(&dir, 10);
    let mut arches = String::from(
        "frame,t,arch_index,arch_index_error,strong_contacts,wall_thrust_n,beam_middle_share\n",
    );
    for k in 0..10 {
        let t = k as f64 * 0.1;
        let _ = writeln!(
            arches,
            "{k},{t},{},0.01,20,0.003,0.5",
            0.02 - 0.01 * k as f64
        );
    }
    write(&dir, "arches.csv", &arches);
    let report = std::fs::read_to_string(write_report(&dir).unwrap()).unwrap();
    let files = referenced_files(&dir, &report);
    for stem in ["settled_vs_peak", "arches_load_cycle", "arches"] {
        assert!(
            files.contains(&dir.join("plots").join(format!("{stem}.png"))),
            "{stem} missing:\n{report}"
        );
    }
    // The settled frame is the last at or before 0.25 s (frame 2), the peak's the one nearest
    // 0.52 s (frame 5); the arch figures name both.
    let svg = std::fs::read_to_string(dir.join("plots/settled_vs_peak.svg")).unwrap();
    assert!(
        svg.contains("settled: t = 0.20000 s (frame 2), arch index +0.020"),
        "settled title"
    );
    assert!(
        svg.contains("push-up peak: t = 0.50000 s (frame 5), arch index -0.050"),
        "peak title"
    );
    // The settled picture sits above the peak's: the PNG is two pictures tall.
    let png = std::fs::read(dir.join("plots/settled_vs_peak.png")).unwrap();
    let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
    let single = std::fs::read(dir.join("plots/force_chains_000000.png")).unwrap();
    let one = u32::from_be_bytes(single[20..24].try_into().unwrap());
    assert_eq!(height, 2 * one, "two pictures one above the other");
    // The loop starts at the last settled frame (t = 0.2 s) and has 8 frames.
    assert!(report.contains("8 frames from t = 0.20000 s"), "{report}");
}

/// A folder of sweeps: cases differing only in their seed are one point, the mean +- its
/// standard error; the page draws the figures against the groups and each sweep's peak
/// networks.
#[test]
fn a_folder_of_sweeps_gets_means_over_packings_with_their_errors() {
    let dir = out_dir("collection");
    let sweep = dir.join("rolling");
    let mut csv = String::from(
        "case,dem.contact.rolling_friction,dem.packing.seed,status,wall_time_s,throughput,\
         figures.scene.arch_index_peak_time_s,figures.scene.arch_reversal,\
         figures.scene.peak_deflection_m,figures.scene.stiffness_ratio,\
         figures.scene.bare_beam_stiffness_n_per_m,figures.scene.unloading_stiffness_n_per_m\n",
    );
    let stiffness = [[1.0, 1.2, 1.1], [1.3, 1.3, 1.6]];
    for (i, rolling) in [0.0, 0.3].iter().enumerate() {
        for seed in 1..=3 {
            let case = format!("case{}_r={rolling}_s={seed}", 3 * i + seed - 1);
            let k = stiffness[i][seed - 1];
            let _ = writeln!(
                csv,
                "{case},{rolling},{seed},ok,1,1,0.5,-0.1,0.001,{k},1000,{}",
                1000.0 + 100.0 * seed as f64
            );
            let folder = sweep.join(&case);
            write(
                &folder,
                "scene.toml",
                &format!(
                    "[dem.packing]\nlayers = 6\nradius_range = [0.0008, 0.0012]\n\
                     [dem.contact]\nrolling_friction = {rolling:?}\nfriction = 0.5\n"
                ),
            );
            write(
                &folder,
                "summary.json",
                &summary(serde_json::json!({ "arch_index_peak_time_s": 0.5 })),
            );
            write_frames(&folder, 10);
        }
    }
    // A failed case is left out of the means.
    let _ = writeln!(
        csv,
        "case9,0.3,4,failed: stopped,1,1,0.5,-0.1,0.001,50.0,1,1"
    );
    write(&sweep, "sweep.csv", &csv);
    let report = std::fs::read_to_string(write_report(&dir).unwrap()).unwrap();
    let files = referenced_files(&dir, &report);
    // The knob grid: rolling resistance is the one knob that takes two values.
    for stem in [
        "collection_bending",
        "collection_knobs",
        "peak_networks_rolling",
    ] {
        assert!(
            files.contains(&dir.join("plots").join(format!("{stem}.png"))),
            "{stem} missing:\n{report}"
        );
    }
    // Means over three packings with standard errors sd / sqrt 3: 1.1 +- 0.057735 and
    // 1.4 +- 0.1; w/d = 1 mm / 2 mm.
    assert!(
        report.contains("| 1 | rolling | rolling_friction=0 | 3 | 6 | 2 | 0 | 0.50000 | - | - | - | 0.50000 +- 0 | 1.1000 +- 0.057735 | - | 1.2000 +- 0.057735 |"),
        "{report}"
    );
    assert!(
        report.contains("| 2 | rolling | rolling_friction=0.3 | 3 | 6 | 2 | 0.30000 |"),
        "{report}"
    );
    assert!(report.contains("1.4000 +- 0.10000"), "{report}");
    let (m, e) = coordinator::post::report::mean_and_error(&[1.0, 1.2, 1.1]);
    assert!((m - 1.1).abs() < 1e-12 && (e - 0.1 / 3f64.sqrt()).abs() < 1e-12);
    // Both groups' peak frames, stacked.
    let svg = std::fs::read_to_string(dir.join("plots/peak_networks_rolling.svg")).unwrap();
    assert!(svg.contains("#1 rolling_friction=0: push-up peak, t = 0.50000 s"));
    assert!(svg.contains("#2 rolling_friction=0.3: push-up peak"));
}
