//! `coordinator accuracy` on the solver dummies (a two-mass oscillator, serial DEM first): the
//! midspan history converges in the coupling step at about the scheme's second order, a case
//! that goes unstable is recorded as unstable, a second invocation reuses the finished cases, and
//! the recommended settings rerun with `coordinator run --set` stay within the tolerance.

use std::path::{Path, PathBuf};
use std::process::Command;

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gleb-accuracy-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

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

fn study(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("accuracy.json")).unwrap()).unwrap()
}

#[test]
fn the_dummy_oscillator_converges_at_second_order_and_the_recommendation_holds() {
    let dir = out_dir("dummy");
    let d = dir.to_str().unwrap();
    // 4e-3 s is past the staggered exchange's stability limit for this oscillator.
    let args = [
        "accuracy",
        "dummy-oscillator",
        "--set",
        "duration=0.1",
        "--param",
        "coupling.dt=4e-3,4e-4,2e-4,1e-4,5e-5",
        "--tolerance",
        "0.01",
        "--out",
        d,
    ];
    let (code, err) = coordinator(&args);
    assert_eq!(code, Some(0), "{err}");
    let a = study(&dir);
    let cases = a["cases"].as_array().unwrap();
    let named = |n: &str| cases.iter().find(|c| c["name"] == n).unwrap();
    assert_eq!(named("k0-0")["status"], "unstable", "{}", named("k0-0"));
    // The errors of the converging cases shrink as the step is halved, at about second order.
    let e: Vec<f64> = (1..4)
        .map(|i| {
            named(&format!("k0-{i}"))["w_mid_history_error"]
                .as_f64()
                .unwrap()
        })
        .collect();
    assert!(e[0] > e[1] && e[1] > e[2], "{e:?}");
    let order = a["convergence"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["figure"] == "w_mid history")
        .and_then(|c| c["observed_order"].as_f64())
        .expect("an observed order");
    // Serial DEM-first is second order in the coupling step. The order is taken from errors
    // against a reference only twice finer than the finest case, which biases it upwards (2.3
    // measured), so the band is [1.5, 3): wide enough for that bias, narrow enough that a first-
    // order exchange (1.0) or a broken study (no order) fails.
    assert!((1.5..3.0).contains(&order), "observed order {order}");
    // A second invocation runs nothing again.
    let (code, err) = coordinator(&args);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("7 case(s) reused"), "{err}");
    // The recommendation, rerun by hand, is within the tolerance of the reference.
    let rec = &a["recommended"];
    let worst = rec["worst_error"].as_f64().unwrap();
    assert!(worst <= 0.01, "{rec}");
    let mut run = vec![
        "run",
        "dummy-oscillator",
        "--quiet",
        "--mode",
        "monolithic",
        "--set",
        "duration=0.1",
    ];
    let sets: Vec<String> = rec["settings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            format!(
                "{}={}",
                s["key"].as_str().unwrap(),
                s["value"].as_str().unwrap()
            )
        })
        .collect();
    for s in &sets {
        run.extend(["--set", s.as_str()]);
    }
    let again = dir.join("again");
    run.extend(["--out", again.to_str().unwrap()]);
    let (code, err) = coordinator(&run);
    assert_eq!(code, Some(0), "{err}");
    let series = |p: &Path| -> Vec<(f64, f64)> {
        let t = std::fs::read_to_string(p.join("timeseries.csv")).unwrap();
        let mut lines = t.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let (it, iw) = (
            head.iter().position(|c| *c == "t").unwrap(),
            head.iter().position(|c| *c == "beam.w_mid").unwrap(),
        );
        lines
            .map(|l| {
                let c: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
                (c[it], c[iw])
            })
            .collect()
    };
    let (mine, theirs) = (
        series(&again),
        series(&dir.join(rec["case"].as_str().unwrap())),
    );
    assert_eq!(
        mine, theirs,
        "the rerun reproduces the recommended case to the bit"
    );
    // One work-precision plot per figure with errors, the judged one with the tolerance and
    // both singled-out cases; the report shows them.
    let md = std::fs::read_to_string(dir.join("accuracy.md")).unwrap();
    for name in ["worst", "w_mid_history"] {
        let svg = std::fs::read_to_string(dir.join(format!("plots/accuracy_{name}.svg"))).unwrap();
        for label in ["Pareto front", "as written", "recommended"] {
            assert!(svg.contains(label), "{name}: {label} missing");
        }
        assert!(md.contains(&format!("plots/accuracy_{name}.png")), "{md}");
    }
    let worst_svg = std::fs::read_to_string(dir.join("plots/accuracy_worst.svg")).unwrap();
    assert!(worst_svg.contains("tolerance 0.01"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_figure_the_study_cannot_judge_is_refused_by_name() {
    let dir = out_dir("bad-figure");
    let (code, err) = coordinator(&[
        "accuracy",
        "dummy-oscillator",
        "--figure",
        "first_frequency",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--figure first_frequency") && err.contains("first_frequency_hz"),
        "{err}"
    );
    assert!(!dir.join("accuracy.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
