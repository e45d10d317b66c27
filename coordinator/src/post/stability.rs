//! `coordinator stability`: each scene with each coupling scheme, tabulated: verdict, the first
//! violation, the worst energy errors, iterations per step, rejections and wall time
//! (`stability.md`, `.csv`, `.json`). The table of docs/stability.md is its output.
//!
//! Every case is a real `coordinator run` through the sweep's runner; a case the guard stops
//! (exit status 3) is a result, not a failure of the study.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::plot::{self, GridCell, OutcomeGrid, RunEnd};
use super::sweep::{Case, Outcome, SweepError, SweepOptions, folder_safe, run_cases, shared_sets};

/// The schemes a scene is run with unless told otherwise: the three staggered ones and the
/// implicit one with each acceleration.
pub const SCHEMES: &[&str] = &[
    "serial-dem-first",
    "serial-beam-first",
    "parallel",
    "implicit",
    "implicit:aitken",
    "implicit:constant",
];

/// The overrides of a scheme name of [`SCHEMES`]' form: `SCHEME` or `implicit:ACCELERATION`.
pub fn scheme_sets(scheme: &str) -> Result<Vec<(String, String)>, SweepError> {
    let (name, acceleration) = match scheme.split_once(':') {
        Some((name, a)) => (name, Some(a)),
        None => (scheme, None),
    };
    let known = [
        "serial-dem-first",
        "serial-beam-first",
        "parallel",
        "implicit",
    ];
    if !known.contains(&name) {
        return Err(SweepError::Invalid(format!(
            "--scheme {scheme}: not one of {} (implicit:ACCELERATION for an acceleration)",
            known.join(", ")
        )));
    }
    let mut sets = vec![("coupling.scheme".to_string(), format!("\"{name}\""))];
    match (name, acceleration) {
        (_, None) => {}
        ("implicit", Some(a @ ("constant" | "aitken" | "iqn-ils"))) => {
            sets.push(("coupling.acceleration".into(), format!("\"{a}\"")));
        }
        (_, Some(a)) => {
            return Err(SweepError::Invalid(format!(
                "--scheme {scheme}: `{a}` is not an acceleration of the implicit scheme \
                 (constant, aitken, iqn-ils)"
            )));
        }
    }
    Ok(sets)
}

/// Run each of `scenes` with each of `schemes` (`base_sets` first in every case) into
/// `out/<scene>/<scheme>`, and write `out/stability.{md,csv,json}`. Returns the path of
/// `stability.md`.
pub fn stability(
    exe: &Path,
    scenes: &[String],
    schemes: &[String],
    base_sets: &[String],
    out: &Path,
    opts: &SweepOptions,
) -> Result<PathBuf, SweepError> {
    if opts.jobs == 0 {
        return Err(SweepError::Invalid("jobs must be at least 1".into()));
    }
    let cases: Vec<Case> = schemes
        .iter()
        .map(|s| {
            Ok(Case {
                name: s.replace(':', "-"),
                values: scheme_sets(s)?,
            })
        })
        .collect::<Result<_, SweepError>>()?;
    let sets = shared_sets(base_sets, &[], opts.jobs);
    let total = scenes.len() * cases.len();
    let mut rows = Vec::with_capacity(total);
    for (k, scene) in scenes.iter().enumerate() {
        let dir = out.join(folder_safe(scene));
        std::fs::create_dir_all(&dir)
            .map_err(|e| SweepError::Io(format!("{}: {e}", dir.display())))?;
        let outcomes = run_cases(exe, scene, &sets, &dir, opts, cases.clone(), |done, n| {
            eprintln!(
                "stability: {scene}: {done} of {n} schemes done ({} of {total} runs)",
                k * n + done
            );
        });
        rows.extend(outcomes.iter().map(|o| row(scene, o)));
    }
    write(out, &rows)
}

/// One case's line of the table.
fn row(scene: &str, o: &Outcome) -> Value {
    let s = o.summary.as_ref();
    let get = |path: &[&str]| {
        let mut v = s?;
        for p in path {
            v = v.get(p)?;
        }
        (!v.is_null()).then(|| v.clone())
    };
    let exit = match &o.error {
        None => "0".to_string(),
        Some(e) if e.contains("status 3") => "3".to_string(),
        Some(e) => e.clone(),
    };
    json!({
        "scene": scene,
        "scheme": o.case.name,
        "exit": exit,
        "verdict": get(&["stability", "verdict"]),
        "first_violation": get(&["stability", "first_violation", "metric"]),
        "violation_t_s": get(&["stability", "first_violation", "t_s"]),
        "worst_interface": get(&["stability", "worst", "interface_energy_error_over_scale"]),
        "worst_created": get(&["stability", "worst", "energy_created_over_scale"]),
        "worst_overlap": get(&["stability", "worst", "max_overlap_ratio"]),
        "iterations_per_step": get(&["implicit", "iterations_per_step"]),
        "steps_not_converged": get(&["implicit", "steps_not_converged"]),
        "rejections": get(&["adaptive", "rejections"]),
        "wall_time_s": get(&["wall_time_s"]),
        "warned": get(&["stability", "warning"]).is_some(),
    })
}

/// The table as a picture: scenes down, schemes across, each run coloured by how it ended, with
/// its exit, its first violation or worst interface energy error, and its iterations per step.
fn picture(rows: &[Value], stem: &Path) -> Result<Vec<PathBuf>, plot::PlotError> {
    let mut scenes: Vec<String> = Vec::new();
    let mut schemes: Vec<String> = Vec::new();
    for r in rows {
        for (list, key) in [(&mut scenes, "scene"), (&mut schemes, "scheme")] {
            let v = cell(&r[key]);
            if !list.contains(&v) {
                list.push(v);
            }
        }
    }
    let grid_cell = |r: &Value| {
        let (exit, verdict) = (cell(&r["exit"]), cell(&r["verdict"]));
        let outcome = match (exit.as_str(), verdict.as_str()) {
            ("0", "stable") if r["warned"] == true => RunEnd::Close,
            ("0", "stable") => RunEnd::Good,
            ("3", _) => RunEnd::Stopped,
            // An exit 0 without the verdict `stable` would be the guard's failure: not green.
            _ => RunEnd::Failed,
        };
        let mut lines = vec![match outcome {
            RunEnd::Stopped => format!(
                "{} at {} s",
                cell(&r["first_violation"]),
                cell(&r["violation_t_s"])
            ),
            RunEnd::Failed if exit != "0" => exit.chars().take(24).collect(),
            _ => format!("interface {}", cell(&r["worst_interface"])),
        }];
        if !r["iterations_per_step"].is_null() {
            lines.push(format!(
                "{} it/step, {} rej.",
                cell(&r["iterations_per_step"]),
                cell(&r["rejections"])
            ));
        }
        if !r["wall_time_s"].is_null() {
            lines.push(format!("{} s wall", cell(&r["wall_time_s"])));
        }
        GridCell { outcome, lines }
    };
    let cells = scenes
        .iter()
        .map(|scene| {
            schemes
                .iter()
                .map(|scheme| {
                    rows.iter()
                        .find(|r| cell(&r["scene"]) == *scene && cell(&r["scheme"]) == *scheme)
                        .map(grid_cell)
                })
                .collect()
        })
        .collect();
    plot::outcome_grid(
        &OutcomeGrid {
            title: "How each scene ended with each scheme".into(),
            rows: scenes,
            columns: schemes,
            cells,
        },
        stem,
    )
}

const COLUMNS: &[&str] = &[
    "scene",
    "scheme",
    "exit",
    "verdict",
    "first_violation",
    "violation_t_s",
    "worst_interface",
    "worst_created",
    "worst_overlap",
    "iterations_per_step",
    "steps_not_converged",
    "rejections",
    "wall_time_s",
];

fn cell(v: &Value) -> String {
    match v {
        Value::Null => "-".into(),
        Value::String(s) => s.clone(),
        Value::Number(n) => match (n.as_u64(), n.as_f64()) {
            (Some(u), _) => u.to_string(),
            (None, Some(x)) if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e4) => format!("{x:.3e}"),
            // Four significant digits: a violation at 1.65 ms must not read 0.0016.
            (None, Some(x)) => {
                let magnitude = if x == 0.0 {
                    -1
                } else {
                    x.abs().log10().floor() as i32
                };
                let decimals = (3 - magnitude).max(0) as usize;
                format!("{x:.decimals$}")
            }
            _ => n.to_string(),
        },
        other => other.to_string(),
    }
}

fn write(out: &Path, rows: &[Value]) -> Result<PathBuf, SweepError> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e: std::io::Error| SweepError::Io(format!("{}: {e}", p.display()))
    };
    let json_path = out.join("stability.json");
    let text = serde_json::to_string_pretty(&json!({ "cases": rows })).expect("JSON");
    std::fs::write(&json_path, text).map_err(io(&json_path))?;
    let cells = |r: &Value| -> Vec<String> { COLUMNS.iter().map(|c| cell(&r[*c])).collect() };
    let csv_path = out.join("stability.csv");
    let mut csv = COLUMNS.join(",") + "\n";
    for r in rows {
        let line: Vec<String> = cells(r).iter().map(|c| c.replace(',', ";")).collect();
        csv.push_str(&line.join(","));
        csv.push('\n');
    }
    std::fs::write(&csv_path, csv).map_err(io(&csv_path))?;
    let md_path = out.join("stability.md");
    let mut md = format!(
        "# Stability\n\n{} run(s). exit 3: the guard stopped the run as unphysical (its first \
         violation and when); worst values are over the energy scale (interface, created) and \
         over the smaller radius (overlap), before the stop; iterations and rejections are the \
         implicit scheme's and step rejection's. Every run's folder is beside this file.\n\n",
        rows.len()
    );
    let _ = writeln!(md, "| {} |", COLUMNS.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(COLUMNS.len()));
    for r in rows {
        let line: Vec<String> = cells(r).iter().map(|c| c.replace('|', "\\|")).collect();
        let _ = writeln!(md, "| {} |", line.join(" | "));
    }
    let unphysical_exit_0: Vec<String> = rows
        .iter()
        .filter(|r| r["exit"] == "0" && r["verdict"] != "stable")
        .map(|r| format!("{} {}", cell(&r["scene"]), cell(&r["scheme"])))
        .collect();
    let _ = writeln!(
        md,
        "\nRuns that exited 0 without the verdict `stable`: {}.",
        if unphysical_exit_0.is_empty() {
            "none".to_string()
        } else {
            unphysical_exit_0.join(", ")
        }
    );
    match picture(rows, &out.join("plots").join("stability")) {
        Ok(_) => md.push_str("\n![each scene with each scheme](plots/stability.png)\n"),
        Err(e) => {
            let _ = writeln!(md, "\n(no picture: {e})");
        }
    }
    std::fs::write(&md_path, md).map_err(io(&md_path))?;
    Ok(md_path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scheme_names_map_to_scene_keys_and_bad_ones_are_refused() {
        assert_eq!(
            scheme_sets("implicit:aitken").unwrap(),
            vec![
                ("coupling.scheme".to_string(), "\"implicit\"".to_string()),
                (
                    "coupling.acceleration".to_string(),
                    "\"aitken\"".to_string()
                )
            ]
        );
        assert_eq!(scheme_sets("parallel").unwrap().len(), 1);
        assert!(scheme_sets("parallel:aitken").is_err());
        assert!(scheme_sets("implicit:newton").is_err());
        assert!(scheme_sets("serial").is_err());
        for s in SCHEMES {
            assert!(scheme_sets(s).is_ok(), "{s}");
        }
    }

    #[test]
    fn table_cells_keep_four_significant_digits() {
        let c = |x: f64| cell(&json!(x));
        assert_eq!(c(0.00165), "0.001650");
        assert_eq!(c(0.2528), "0.2528");
        assert_eq!(c(3.14659), "3.147");
        assert_eq!(c(412.7), "412.7");
        assert_eq!(c(4127.0), "4127");
        assert_eq!(c(0.0), "0.0000");
        assert_eq!(c(2.5e-6), "2.500e-6");
        assert_eq!(c(7.0), "7.000");
        assert_eq!(cell(&json!(7)), "7");
    }
}
