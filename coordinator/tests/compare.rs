//! `coordinator compare` and `run --mode both`, on output folders of the solver dummies (short
//! runs: the whole file takes about a second) and on copies of them altered by hand.

use std::path::{Path, PathBuf};
use std::process::Command;

use coordinator::post::compare::{self, Comparison, Options, Tolerance, Unmatched, Verdict};
use coordinator::{Mode, RunOptions, Scene};

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gleb-compare-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Run the dummy scene monolithic into `out` (0.05 s, 50 rows unless `sets` say otherwise).
fn run_dummy(out: &Path, sets: &[&str]) -> Result<(), coordinator::RunError> {
    let sets: Vec<String> = std::iter::once("duration=0.05")
        .chain(sets.iter().copied())
        .map(String::from)
        .collect();
    let scene = Scene::load("dummy-oscillator", &sets).expect("scene");
    let opts = RunOptions {
        mode: Mode::Monolithic,
        out: out.to_path_buf(),
        progress: false,
        restart: None,
    };
    coordinator::run(&scene, &opts).map(|_| ())
}

fn copy_run(from: &Path, to: &Path) {
    for f in ["scene.toml", "timeseries.csv", "summary.json"] {
        std::fs::copy(from.join(f), to.join(f)).unwrap();
    }
}

fn exact(a: &Path, b: &Path) -> Comparison {
    compare::compare(a, b, &Options::default()).expect("comparable")
}

fn within(a: &Path, b: &Path, rel: f64) -> Comparison {
    let opts = Options {
        tolerance: Tolerance {
            rel: Some(rel),
            abs: None,
        },
        ..Options::default()
    };
    compare::compare(a, b, &opts).expect("comparable")
}

fn column<'a>(c: &'a Comparison, name: &str) -> &'a compare::Column {
    c.columns.iter().find(|x| x.name == name).unwrap()
}

fn coordinator_cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_coordinator"))
}

#[test]
fn two_runs_of_one_scene_compare_identical() {
    let (a, b) = (out_dir("same-a"), out_dir("same-b"));
    run_dummy(&a, &[]).unwrap();
    run_dummy(&b, &[]).unwrap();
    let c = exact(&a, &b);
    assert!(c.identical() && c.passes(), "{}", compare::render(&c));
    assert!(c.scene.is_empty() && c.unmatched.is_empty() && c.figures.is_empty());
    assert_eq!((c.rows.a, c.rows.b), (50, 50));
    assert_eq!(c.columns.len(), 15);
    assert!(c.figures_compared > 10, "the figures are compared");
    assert!(compare::render(&c).contains("verdict:       IDENTICAL"));
}

#[test]
fn one_changed_float_is_found_at_its_row_and_column() {
    let (a, b) = (out_dir("float-a"), out_dir("float-b"));
    run_dummy(&a, &[]).unwrap();
    copy_run(&a, &b);
    // The next float up in row 17 of `beam.w_mid`: the smallest change there is.
    let text = std::fs::read_to_string(b.join("timeseries.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let col = lines[0].split(',').position(|c| c == "beam.w_mid").unwrap();
    let mut cells: Vec<String> = lines[18].split(',').map(String::from).collect();
    let t: f64 = cells[1].parse().unwrap();
    let w: f64 = cells[col].parse().unwrap();
    cells[col] = f64::from_bits(w.to_bits() + 1).to_string();
    lines[18] = cells.join(",");
    std::fs::write(b.join("timeseries.csv"), lines.join("\n") + "\n").unwrap();

    let c = exact(&a, &b);
    assert!(!c.passes(), "{}", compare::render(&c));
    let x = column(&c, "beam.w_mid");
    assert_eq!(x.verdict, Verdict::Outside);
    assert_eq!(x.rows_out, 1);
    let p = x.first_out.unwrap();
    assert_eq!((p.row, p.t, p.a), (17, t, w));
    assert!(x.max_abs > 0.0 && x.max_abs < 1e-18, "{}", x.max_abs);
    let others = c.columns.iter().filter(|x| x.name != "beam.w_mid");
    assert!(others.into_iter().all(|x| x.verdict == Verdict::Identical));
    assert_eq!(c.problems, ["1 column(s) differ: beam.w_mid"]);
    assert!(compare::render(&c).contains("row 17, t = 0.018 s"));
    // One ulp is within any tolerance.
    let c = within(&a, &b, 1e-12);
    assert!(c.passes() && !c.identical());
    assert_eq!(column(&c, "beam.w_mid").verdict, Verdict::Within);
}

#[test]
fn halving_the_layer_substep_agrees_to_a_loose_tolerance_not_a_tight_one() {
    // Swapping the beam for the dummy beam is not a meaningful comparison here: the dummy beam
    // is a rigid plate on a spring, another system than the FEM beam, so the two agree to no
    // tolerance. A numerical knob stands in: the layer's substep halved (dem_substeps 10 -> 20)
    // over the full 0.5 s of the dummy scene. Measured: the tube fails from a relative tolerance
    // of 1e-5 (3 columns: the kinetic energies and the contact spring's energy, whose peaks
    // move by about 1e-5 of their range) and passes at 3e-5; hence 1e-4 passes and 1e-6 fails.
    let (a, b) = (out_dir("substeps-a"), out_dir("substeps-b"));
    run_dummy(&a, &["duration=0.5"]).unwrap();
    run_dummy(&b, &["duration=0.5", "dem.substeps=20"]).unwrap();
    let c = exact(&a, &b);
    assert!(!c.passes());
    assert_eq!(c.scene.len(), 1);
    assert_eq!(c.scene[0].key, "dem.substeps");
    assert_eq!(
        (c.scene[0].a.as_deref(), c.scene[0].b.as_deref()),
        (Some("10"), Some("20"))
    );
    let loose = within(&a, &b, 1e-4);
    assert!(loose.passes(), "{}", compare::render(&loose));
    assert!(!loose.identical());
    assert_eq!(column(&loose, "beam.w_mid").verdict, Verdict::Within);
    let tight = within(&a, &b, 1e-6);
    assert!(!tight.passes(), "{}", compare::render(&tight));
    assert_eq!(column(&tight, "beam.w_mid").verdict, Verdict::Outside);
    // The scene's own parameters stay identical.
    assert_eq!(column(&tight, "t").verdict, Verdict::Identical);
}

#[test]
fn a_beam_swapped_by_path_for_the_same_code_is_identical() {
    use std::os::unix::fs::PermissionsExt;
    // An outside beam executable (`beam.solver` = a path) that is the beam dummy under
    // another name, coupled, against the built-in dummy run monolithic: the same bits.
    let bin = out_dir("swap-bin");
    let beam = bin.join("my-beam");
    std::fs::write(
        &beam,
        format!(
            "#!/bin/bash\nexec {} participant --kind dummy-beam \"${{@:2}}\"\n",
            env!("CARGO_BIN_EXE_coordinator")
        ),
    )
    .unwrap();
    std::fs::set_permissions(&beam, std::fs::Permissions::from_mode(0o755)).unwrap();
    let (a, b) = (out_dir("swap-a"), out_dir("swap-b"));
    run_dummy(&a, &[]).unwrap();
    let run = coordinator_cli()
        .args([
            "run",
            "dummy-oscillator",
            "--quiet",
            "--set",
            "duration=0.05",
        ])
        .arg("--set")
        .arg(format!("beam.solver=\"{}\"", beam.display()))
        .arg("--out")
        .arg(&b)
        .output()
        .unwrap();
    assert!(run.status.success(), "{run:?}");
    let c = exact(&a, &b);
    assert!(c.identical(), "{}", compare::render(&c));
    assert_eq!(c.scene.len(), 1, "only the beam differs: {:?}", c.scene);
    assert_eq!(c.scene[0].key, "beam.solver");
}

#[test]
fn a_run_that_stopped_early_is_reported_as_such() {
    let (a, b) = (out_dir("early-a"), out_dir("early-b"));
    run_dummy(&a, &[]).unwrap();
    // The layer fails at t = 0.02 s: B has the rows written so far and no summary.json.
    let fault = "dummy.fault={in=\"layer\",at=0.02,outcome=\"error\"}";
    assert!(run_dummy(&b, &[fault]).is_err());
    // And its last row was cut short as by a kill mid-write.
    let mut text = std::fs::read_to_string(b.join("timeseries.csv")).unwrap();
    text.push_str("21,0.021,1.5");
    std::fs::write(b.join("timeseries.csv"), text).unwrap();
    let c = exact(&a, &b);
    assert!(!c.passes());
    assert_eq!((c.rows.a, c.rows.b, c.rows.cut_short), (50, 20, (0, 1)));
    assert_eq!(
        c.problems,
        [
            "B stopped early: 20 rows to t = 0.02 against A's 50 rows to t = 0.05",
            "B's timeseries.csv has 1 row(s) cut short (the run stopped while writing), left out",
            "B has no summary.json (the run did not finish): its figures are not compared",
        ],
        "{}",
        compare::render(&c)
    );
    // The rows it has are A's.
    assert!(c.columns.iter().all(|x| x.verdict == Verdict::Identical));
}

#[test]
fn missing_extra_and_renamed_columns_and_other_times_are_named() {
    let (a, b) = (out_dir("cols-a"), out_dir("cols-b"));
    run_dummy(&a, &[]).unwrap();
    copy_run(&a, &b);
    // B: `beam.w_mid` renamed, `dem.height` dropped, a column `extra` added.
    let text = std::fs::read_to_string(b.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let drop = header.iter().position(|c| *c == "dem.height").unwrap();
    let edited: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells.remove(drop);
            cells.push(if i == 0 { "extra" } else { "0" });
            cells.join(",").replace("beam.w_mid", "beam.w_centre")
        })
        .collect();
    std::fs::write(b.join("timeseries.csv"), edited.join("\n") + "\n").unwrap();
    let c = within(&a, &b, 1e-3);
    assert!(!c.passes());
    assert_eq!(
        c.unmatched,
        [
            Unmatched::Renamed {
                a: "beam.w_mid".into(),
                b: "beam.w_centre".into()
            },
            Unmatched::MissingInB {
                name: "dem.height".into()
            },
            Unmatched::ExtraInB {
                name: "extra".into()
            },
        ]
    );
    let shown = compare::render(&c);
    for line in [
        "column `beam.w_mid` of A is called `beam.w_centre` in B (same values)",
        "column `dem.height` is in A, not in B",
        "column `extra` is in B, not in A",
    ] {
        assert!(shown.contains(line), "{shown}");
    }
    assert_eq!(c.columns.len(), 13, "the other columns are still compared");

    // A run that finished a shorter duration ends earlier; it did not stop early.
    let short = out_dir("cols-short");
    run_dummy(&short, &["duration=0.03"]).unwrap();
    assert_eq!(
        exact(&a, &short).problems[0],
        "B ends earlier: 30 rows to t = 0.03 against A's 50 rows to t = 0.05"
    );

    // Rows every 2 ms against every 1 ms: the same span, other times.
    let other = out_dir("cols-other");
    run_dummy(&other, &["output.interval=2e-3"]).unwrap();
    let c = exact(&a, &other);
    assert_eq!(c.rows.first_time_mismatch, Some((0, 0.001, 0.002)));
    assert!(
        c.problems
            .contains(&"A has 50 rows and B 25 over the same span: rows at different times".into()),
        "{:?}",
        c.problems
    );
}

#[test]
fn the_command_line_exits_0_1_or_2_and_speaks_json() {
    let (a, b, broken) = (out_dir("cli-a"), out_dir("cli-b"), out_dir("cli-broken"));
    run_dummy(&a, &[]).unwrap();
    run_dummy(&b, &["dem.substeps=20"]).unwrap();
    let status = |args: &[&Path], extra: &[&str]| {
        let out = coordinator_cli()
            .arg("compare")
            .args(args)
            .args(extra)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    assert_eq!(status(&[&a, &a], &["--no-plots"]).0, Some(0));
    let (code, text, _) = status(&[&a, &b], &[]);
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("DIFFERENT"));
    assert!(
        b.join("compare/beam_w_mid.png").is_file(),
        "the overlay plot"
    );
    let (code, text, _) = status(&[&a, &b], &["--tolerance", "1e-3", "--json"]);
    assert_eq!(code, Some(0), "{text}");
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["problems"], serde_json::json!([]));
    assert_eq!(json["scene"][0]["key"], "dem.substeps");
    let (code, text, _) = status(&[&a, &b], &["--series", "beam.w_mid,t", "--no-plots"]);
    assert_eq!(code, Some(1));
    assert!(text.contains("2 column(s) in both"), "{text}");
    // Unreadable input: exit 2, naming the file and the reason.
    let (code, _, err) = status(&[&a, &broken], &[]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("timeseries.csv") && err.contains("No such file"),
        "{err}"
    );
    copy_run(&a, &broken);
    std::fs::write(broken.join("summary.json"), "{ not json").unwrap();
    let (code, _, err) = status(&[&a, &broken], &[]);
    assert_eq!(code, Some(2));
    assert!(err.contains("summary.json: key must be a string"), "{err}");
}

#[test]
fn run_mode_both_runs_coupled_and_monolithic_and_finds_them_identical() {
    let out = out_dir("both");
    let run = coordinator_cli()
        .args(["run", "dummy-oscillator", "--mode", "both", "--quiet"])
        .args(["--set", "duration=0.02", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert_eq!(run.status.code(), Some(0), "{stdout}{run:?}");
    assert!(stdout.contains("coupled and monolithic runs are identical to the bit"));
    for mode in ["coupled", "monolithic"] {
        let summary = std::fs::read_to_string(out.join(mode).join("summary.json")).unwrap();
        let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
        assert_eq!(summary["mode"], mode);
    }
}
