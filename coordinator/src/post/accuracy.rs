//! `coordinator accuracy`: a work-precision study of a scene. How wrong is each figure, and what
//! is the cheapest setting that gets it right to the tolerance?
//!
//! Every case is a real `coordinator run` (through [`super::sweep`]'s runner): the scene as
//! written; each knob at each of its values with the others as written; the reference, every knob
//! at its finest value; and, once those are in, the combination of each knob's coarsest value
//! that kept the errors within the tolerance on its own. Errors are against the reference
//! (discretization error); the model error of the study (its figure against the closed form, e.g.
//! `frequency_ratio`) is reported beside it, separately. How far the reference itself is from
//! converged is measured on each knob: the change between its two finest values, and the
//! observed order of convergence from its three finest.
//!
//! Knob values are given coarse to fine (`--param coupling.dt=6e-4,3e-4,1.5e-4`). Without
//! `--param` the knobs are the coupling step (four times to half the scene's) and the DEM
//! substeps (a quarter to twice). Knobs that change the physics (contact stiffness, damping,
//! friction) are allowed, but flagged as model knobs.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use serde_json::{Value, json};

use super::plot::{self, FrontPoint, SpeedErrorFront};
use super::sweep::{self, Case, Outcome, SweepError, SweepOptions};
use super::table::Table;
use crate::registry::{self, Role};
use crate::scene::Scene;

/// The study figures whose discretization error decides the recommendation, and each one's
/// model-error companion (against a closed form), when the study has one.
const FIGURES: [(&str, Option<&str>); 6] = [
    ("first_frequency_hz", Some("frequency_ratio")),
    ("damping_ratio", None),
    ("static_deflection_m", Some("deflection_ratio")),
    ("bending_stiffness_n_per_m", Some("stiffness_ratio")),
    // The forced vibration's first sweep (its smallest drive in the built-in scene).
    (
        "first_sweep_resonance_frequency_hz",
        Some("first_sweep_resonance_ratio"),
    ),
    ("first_sweep_peak_amplitude_m", None),
];

/// Words in a key that make it a model knob: it changes the physics, not its resolution.
const MODEL_WORDS: [&str; 6] = [
    "contact.",
    "damping",
    "friction",
    "restitution",
    "stiffness",
    "density",
];

/// A setting the study varies, its values coarse to fine.
#[derive(Debug, Clone, PartialEq)]
pub struct Knob {
    /// Dotted scene key.
    pub key: String,
    /// Its values as TOML, coarsest first.
    pub values: Vec<String>,
    /// Whether it changes the model rather than its resolution.
    pub model: bool,
}

impl Knob {
    /// A knob with `values` coarse to fine; a model knob if its key names physics.
    pub fn new(key: &str, values: Vec<String>) -> Knob {
        Knob {
            model: MODEL_WORDS.iter().any(|w| key.contains(w)),
            key: key.to_string(),
            values,
        }
    }
}

/// How the study runs.
#[derive(Debug, Clone)]
pub struct AccuracyOptions {
    /// Relative error a figure may have, e.g. 0.01.
    pub tolerance: f64,
    /// The knobs; empty: the coupling step and the DEM substeps.
    pub knobs: Vec<Knob>,
    /// The figures whose errors decide the recommendation; empty: the study's own (see
    /// [`criterion_figures`]).
    pub figures: Vec<String>,
    /// Overrides every case gets.
    pub sets: Vec<String>,
    /// How each case runs (jobs, mode, timeout).
    pub run: SweepOptions,
}

/// The figure each study is about: the one whose error decides, unless `--figure` says others
/// (a forced vibration's: the resonance of its first sweep). A scene without a study is judged
/// by its midspan history.
pub fn criterion_figures(scene: &Scene) -> Vec<String> {
    let figure = match super::study_of(scene) {
        Ok(Some(s)) => match s.name() {
            "settle" => "static_deflection_m",
            "bending" => "bending_stiffness_n_per_m",
            "forced-vibration" => "first_sweep_resonance_frequency_hz",
            _ => "first_frequency_hz",
        },
        _ => return Vec::new(),
    };
    vec![figure.to_string()]
}

/// The default knobs of `scene`: the coupling step from four times to half the scene's, and the
/// DEM's substeps from a quarter to twice, when the granular solver says how many it takes.
pub fn default_knobs(scene: &Scene) -> Vec<Knob> {
    let dt = scene.coupling.dt;
    let mut knobs = vec![Knob::new(
        "coupling.dt",
        [4.0, 2.0, 1.0, 0.5]
            .iter()
            .map(|f| format!("{:e}", f * dt))
            .collect(),
    )];
    if let Some(n) = registry::facts(Role::Dem, scene).substeps {
        let mut values: Vec<usize> = vec![(n / 4).max(1), (n / 2).max(1), n, 2 * n];
        values.dedup();
        knobs.push(Knob::new(
            "dem.substeps",
            values.iter().map(usize::to_string).collect(),
        ));
    }
    knobs
}

/// A case of the study: which knob values it sets, and its role.
#[derive(Debug, Clone)]
struct Planned {
    case: Case,
    role: &'static str,
}

fn case(name: &str, values: Vec<(String, String)>, role: &'static str) -> Planned {
    Planned {
        case: Case {
            name: name.to_string(),
            values,
        },
        role,
    }
}

/// The first batch: the scene as written, each knob's values one at a time, the reference.
fn first_batch(knobs: &[Knob]) -> Vec<Planned> {
    let mut plan = vec![case("as-written", Vec::new(), "as written")];
    for (k, knob) in knobs.iter().enumerate() {
        for (i, v) in knob.values.iter().enumerate() {
            plan.push(case(
                &format!("k{k}-{i}"),
                vec![(knob.key.clone(), v.clone())],
                "one knob",
            ));
        }
    }
    let finest = knobs
        .iter()
        .map(|k| (k.key.clone(), k.values.last().cloned().unwrap_or_default()))
        .collect();
    plan.push(case("reference", finest, "reference"));
    plan
}

/// What one case found.
#[derive(Debug, Clone)]
struct Result_ {
    name: String,
    role: &'static str,
    values: Vec<(String, String)>,
    status: String,
    wall_s: Option<f64>,
    compute_s: Option<f64>,
    figures: Vec<(String, f64)>,
    interface_energy_error: Option<f64>,
    dem_ledger_residual: Option<f64>,
    history: Option<Vec<(f64, f64)>>,
}

fn summary_f64(s: &Value, pointer: &str) -> Option<f64> {
    s.pointer(pointer).and_then(Value::as_f64)
}

fn result_of(planned: &Planned, o: &Outcome, dir: &Path) -> Result_ {
    let s = o.summary.as_ref();
    let verdict = s
        .and_then(|s| s.pointer("/stability/verdict"))
        .and_then(Value::as_str);
    let status = match (&o.error, verdict) {
        (_, Some("unstable")) => "unstable".to_string(),
        (None, _) => "ok".to_string(),
        (Some(e), _) => format!("failed: {e}"),
    };
    let figures = s
        .and_then(|s| s.pointer("/figures/scene"))
        .and_then(Value::as_object)
        .map(|m| {
            m.iter()
                .filter_map(|(k, v)| v.as_f64().map(|x| (k.clone(), x)))
                .collect()
        })
        .unwrap_or_default();
    let interface_energy_error = s.and_then(|s| {
        let e = summary_f64(s, "/energy/interface_energy_error_j")?;
        let b = summary_f64(s, "/energy/dem_boundary_work_j")?;
        let i = summary_f64(s, "/energy/beam_interface_work_j")?;
        let moved = b.abs().max(i.abs());
        (moved > 0.0).then(|| e.abs() / moved)
    });
    let compute_s = s.and_then(|s| {
        Some(
            summary_f64(s, "/participants/beam/compute_time_s")?
                + summary_f64(s, "/participants/dem/compute_time_s")?,
        )
    });
    let series = Table::read(&dir.join(&o.case.name).join("timeseries.csv")).ok();
    let history = series.as_ref().and_then(|t| {
        Some(
            t.numbers("t")?
                .into_iter()
                .zip(t.numbers("beam.w_mid")?)
                .collect(),
        )
    });
    let dem_ledger_residual = series.as_ref().and_then(ledger_residual);
    Result_ {
        name: o.case.name.clone(),
        role: planned.role,
        values: o.case.values.clone(),
        status,
        wall_s: s.and_then(|s| summary_f64(s, "/wall_time_s")),
        compute_s,
        figures,
        interface_energy_error,
        dem_ledger_residual,
        history,
    }
}

/// The granular side's energy ledger residual over the run: the change of `kinetic + stored +
/// dissipated - gravity work - boundary work` from the first row to the last (zero but for the
/// DEM integrator's error), over the largest sum of those terms' magnitudes in any row (the
/// energy the ledger books). `None` for a granular participant without these observables.
fn ledger_residual(t: &Table) -> Option<f64> {
    let col = |k: &str| t.numbers(&format!("dem.{k}"));
    let (ke, stored, dissipated) = (
        col("kinetic_energy")?,
        col("stored_energy")?,
        col("dissipated_energy")?,
    );
    let (gravity, boundary) = (col("gravity_work")?, col("boundary_work")?);
    let ledger = |i: usize| ke[i] + stored[i] + dissipated[i] - gravity[i] - boundary[i];
    let booked = |i: usize| {
        ke[i].abs() + stored[i].abs() + dissipated[i].abs() + gravity[i].abs() + boundary[i].abs()
    };
    let last = ke.len().checked_sub(1)?;
    let scale = (0..=last).map(booked).fold(0.0, f64::max);
    (scale > 0.0).then(|| (ledger(last) - ledger(0)).abs() / scale)
}

impl Result_ {
    /// Its midspan history's error against the reference's, if both have one.
    fn history_error(&self, reference: &Result_) -> Option<f64> {
        history_error(self.history.as_ref()?, reference.history.as_ref()?)
    }

    fn figure(&self, name: &str) -> Option<f64> {
        self.figures
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| *v)
    }

    fn ok(&self) -> bool {
        self.status == "ok"
    }
}

/// The midspan history's RMS difference from the reference's, over the reference's RMS, at the
/// case's rows inside the reference's span (the reference interpolated linearly).
fn history_error(case: &[(f64, f64)], reference: &[(f64, f64)]) -> Option<f64> {
    let (first, last) = (reference.first()?.0, reference.last()?.0);
    let mut j = 0;
    let (mut diff, mut norm, mut n) = (0.0, 0.0, 0usize);
    for &(t, w) in case.iter().filter(|(t, _)| *t >= first && *t <= last) {
        while j + 1 < reference.len() && reference[j + 1].0 < t {
            j += 1;
        }
        let (t0, w0) = reference[j];
        let (t1, w1) = reference.get(j + 1).copied().unwrap_or((t0, w0));
        let r = if t1 > t0 {
            w0 + (w1 - w0) * (t - t0) / (t1 - t0)
        } else {
            w0
        };
        diff += (w - r) * (w - r);
        norm += r * r;
        n += 1;
    }
    (n > 0 && norm > 0.0).then(|| (diff / norm).sqrt())
}

/// The relative discretization error of every criterion figure of `r` against the reference.
fn errors(r: &Result_, reference: &Result_) -> Vec<(String, f64)> {
    FIGURES
        .iter()
        .map(|(name, _)| *name)
        .filter_map(|name| {
            let (a, b) = (r.figure(name)?, reference.figure(name)?);
            (b != 0.0).then(|| (name.to_string(), ((a - b) / b).abs()))
        })
        .collect()
}

/// The largest error of the `criteria` figures (all the study's when empty), or, for a scene
/// without a study, of the midspan history; infinity for a case that failed or lacks them.
fn worst(r: &Result_, reference: &Result_, criteria: &[String]) -> f64 {
    if !r.ok() {
        return f64::INFINITY;
    }
    let history = || r.history_error(reference);
    let mut e = errors(r, reference);
    e.retain(|(k, _)| criteria.is_empty() || criteria.contains(k));
    // The measures every scene has, by name.
    for (name, value) in [
        (HISTORY, history()),
        (ENERGY, r.interface_energy_error),
        (LEDGER, r.dem_ledger_residual),
    ] {
        if criteria.iter().any(|c| c == name) {
            e.push((name.to_string(), value.unwrap_or(f64::INFINITY)));
        }
    }
    if e.is_empty() && criteria.is_empty() {
        return history().unwrap_or(f64::INFINITY);
    }
    if e.len() < criteria.len() {
        return f64::INFINITY;
    }
    e.iter().map(|(_, v)| *v).fold(0.0, f64::max)
}

/// `--figure` names of the midspan history's error against the reference, of the interface
/// energy error and of the granular side's ledger residual (these two their values themselves:
/// the energy should close whatever the reference does).
pub const HISTORY: &str = "w_mid_history";
/// See [`HISTORY`].
pub const ENERGY: &str = "interface_energy_error";
/// See [`HISTORY`].
pub const LEDGER: &str = "dem_ledger_residual";

/// The error of one figure of `r` (a study figure, or [`HISTORY`], [`ENERGY`], [`LEDGER`]).
fn error_of(r: &Result_, reference: &Result_, name: &str) -> Option<f64> {
    match name {
        HISTORY => r.history_error(reference),
        ENERGY => r.interface_energy_error,
        LEDGER => r.dem_ledger_residual,
        _ => errors(r, reference)
            .into_iter()
            .find(|(k, _)| k == name)
            .map(|(_, e)| e),
    }
}

/// Observed order of convergence of `figure` on a knob from its three finest values (others as
/// written): `ln(|f1 - f2| / |f2 - f3|) / ln(r)`, `r` the ratio of the values' spacing.
fn observed_order(knob: &Knob, results: &[Result_], k: usize, figure: &str) -> Option<f64> {
    let n = knob.values.len();
    if n < 3 {
        return None;
    }
    let value = |i: usize| -> Option<(f64, f64)> {
        let r = results.iter().find(|r| r.name == format!("k{k}-{i}"))?;
        Some((knob.values[i].parse::<f64>().ok()?, r.figure(figure)?))
    };
    let ((h1, f1), (h2, f2), (h3, f3)) = (value(n - 3)?, value(n - 2)?, value(n - 1)?);
    let ratio = (h1 / h2).max(h2 / h1);
    if ((h2 / h3).max(h3 / h2) - ratio).abs() > 1e-6 * ratio {
        return None; // not a geometric sequence: no single ratio to take the order over
    }
    let (d1, d2) = ((f1 - f2).abs(), (f2 - f3).abs());
    (d1 > 0.0 && d2 > 0.0 && ratio > 1.0).then(|| (d1 / d2).ln() / ratio.ln())
}

/// Run the study of `scene` (a file or built-in name, loaded as `loaded`) into `out`; returns
/// the path of `accuracy.md`.
pub fn accuracy(
    scene: &str,
    loaded: &Scene,
    opts: &AccuracyOptions,
    out: &Path,
) -> Result<PathBuf, SweepError> {
    let exe = sweep::coordinator_executable()?;
    let criteria = if opts.figures.is_empty() {
        criterion_figures(loaded)
    } else {
        opts.figures.clone()
    };
    let known: Vec<&str> = FIGURES
        .iter()
        .map(|(f, _)| *f)
        .chain([HISTORY, ENERGY, LEDGER])
        .collect();
    if let Some(bad) = criteria.iter().find(|c| !known.contains(&c.as_str())) {
        return Err(SweepError::Invalid(format!(
            "--figure {bad}: not a figure the study can judge; one of {}",
            known.join(", ")
        )));
    }
    let knobs = if opts.knobs.is_empty() {
        default_knobs(loaded)
    } else {
        opts.knobs.clone()
    };
    if let Some(k) = knobs.iter().find(|k| k.values.is_empty()) {
        return Err(SweepError::Invalid(format!(
            "knob `{}` has no values",
            k.key
        )));
    }
    if !(opts.tolerance > 0.0 && opts.tolerance.is_finite()) {
        return Err(SweepError::Invalid(format!(
            "--tolerance must be positive, got {}",
            opts.tolerance
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| SweepError::Io(format!("{}: {e}", out.display())))?;
    let params: Vec<(String, Vec<String>)> = knobs
        .iter()
        .map(|k| (k.key.clone(), k.values.clone()))
        .collect();
    let base = sweep::shared_sets(&opts.sets, &params, opts.run.jobs);
    let started = Instant::now();
    let mut plan = first_batch(&knobs);
    let mut results = run_batch(&exe, scene, &base, out, &opts.run, &plan, started);
    let reference = results
        .last()
        .cloned()
        .expect("the plan ends with the reference");
    // Combinations of the knob values that kept the errors within the tolerance on their own,
    // cheapest first by the product of their measured speed-ups; a combination can still fail
    // (a DEM step past its limit) or miss the tolerance, so up to three are tried.
    let written_wall = results
        .iter()
        .find(|r| r.role == "as written")
        .and_then(|r| r.wall_s);
    let passing: Vec<Vec<(String, f64)>> = knobs
        .iter()
        .enumerate()
        .map(|(k, knob)| {
            (0..knob.values.len())
                .filter_map(|i| {
                    let r = results.iter().find(|r| r.name == format!("k{k}-{i}"))?;
                    (worst(r, &reference, &criteria) <= opts.tolerance)
                        .then_some((knob.values[i].clone(), r.wall_s? / written_wall?))
                })
                .collect()
        })
        .collect();
    let mut combos: Vec<(Vec<(String, String)>, f64)> = vec![(Vec::new(), 1.0)];
    for (knob, values) in knobs.iter().zip(&passing) {
        combos = combos
            .into_iter()
            .flat_map(|(set, cost)| {
                values.iter().map(move |(v, c)| {
                    let mut next = set.clone();
                    next.push((knob.key.clone(), v.clone()));
                    (next, cost * c)
                })
            })
            .collect();
    }
    let cheapest_single = passing
        .iter()
        .flatten()
        .map(|(_, c)| *c)
        .fold(f64::INFINITY, f64::min);
    combos.retain(|(set, cost)| set.len() > 1 && *cost < cheapest_single);
    combos.sort_by(|a, b| a.1.total_cmp(&b.1));
    if knobs.len() > 1 && reference.ok() {
        for (n, (set, _)) in combos.into_iter().take(3).enumerate() {
            let extra = vec![case(&format!("combined-{n}"), set, "combined")];
            let ran = run_batch(&exe, scene, &base, out, &opts.run, &extra, started);
            let done = ran
                .iter()
                .any(|r| worst(r, &reference, &criteria) <= opts.tolerance);
            results.extend(ran);
            plan.extend(extra);
            if done {
                break;
            }
        }
    }
    write_outputs(loaded, &knobs, &criteria, opts, &results, out)
}

/// Run the cases of `plan` not already finished in `out` by the same executable with the same
/// overrides (both recorded in `<case>/sets.txt`), with progress and an estimate of the time
/// left.
fn run_batch(
    exe: &Path,
    scene: &str,
    base: &[String],
    out: &Path,
    run: &SweepOptions,
    plan: &[Planned],
    started: Instant,
) -> Vec<Result_> {
    // A case is reused only if the same executable ran it: a rebuilt coordinator (its solvers,
    // its studies) may compute other figures from the same settings.
    let build = std::fs::metadata(exe)
        .and_then(|m| Ok((m.len(), m.modified()?)))
        .map_or_else(
            |_| "# build unknown".to_string(),
            |(len, at)| format!("# build {} bytes, modified {at:?}", len),
        );
    let sets_of = |p: &Planned| -> String {
        let mut lines: Vec<String> = vec![build.clone()];
        lines.extend_from_slice(base);
        lines.extend(
            p.case
                .values
                .iter()
                .map(|(k, v)| format!("{k}={}", sweep::as_toml_value(v))),
        );
        lines.join("\n") + "\n"
    };
    let finished = |p: &Planned| {
        let dir = out.join(&p.case.name);
        std::fs::read_to_string(dir.join("sets.txt")).is_ok_and(|s| s == sets_of(p))
            && dir.join("summary.json").is_file()
    };
    let todo: Vec<Case> = plan
        .iter()
        .filter(|p| !finished(p))
        .map(|p| p.case.clone())
        .collect();
    let reused = plan.len() - todo.len();
    if reused > 0 {
        eprintln!("accuracy: {reused} case(s) reused from {}", out.display());
    }
    let progress = Mutex::new(());
    let ran = sweep::run_cases(exe, scene, base, out, run, todo, |done, total| {
        let _lock = progress.lock();
        let elapsed = started.elapsed().as_secs_f64();
        let left = elapsed / done as f64 * (total - done) as f64;
        eprintln!("accuracy: {done}/{total} cases done, about {left:.0} s left");
    });
    plan.iter()
        .map(|p| {
            let outcome = match ran.iter().find(|o| o.case.name == p.case.name) {
                Some(o) => {
                    let _ = std::fs::write(out.join(&p.case.name).join("sets.txt"), sets_of(p));
                    o.clone()
                }
                None => Outcome {
                    case: p.case.clone(),
                    error: None,
                    summary: std::fs::read_to_string(out.join(&p.case.name).join("summary.json"))
                        .ok()
                        .and_then(|t| serde_json::from_str(&t).ok()),
                },
            };
            result_of(p, &outcome, out)
        })
        .collect()
}

fn write_outputs(
    scene: &Scene,
    knobs: &[Knob],
    criteria: &[String],
    opts: &AccuracyOptions,
    results: &[Result_],
    out: &Path,
) -> Result<PathBuf, SweepError> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e: std::io::Error| SweepError::Io(format!("{}: {e}", p.display()))
    };
    let reference = results
        .iter()
        .find(|r| r.role == "reference")
        .expect("a reference case");
    let written = results.iter().find(|r| r.role == "as written");
    let throughput = |r: &Result_| r.wall_s.map(|w| scene.duration / w);
    let points: Vec<FrontPoint> = results
        .iter()
        .map(|r| FrontPoint {
            label: r.name.clone(),
            error: worst(r, reference, criteria),
            throughput: throughput(r).unwrap_or(0.0),
        })
        .collect();
    let candidates: Vec<usize> = (0..results.len())
        .filter(|&i| results[i].ok() && points[i].error.is_finite() && points[i].throughput > 0.0)
        .collect();
    let front_points: Vec<FrontPoint> = candidates.iter().map(|&i| points[i].clone()).collect();
    let pareto: Vec<&str> = plot::pareto_front(&front_points)
        .into_iter()
        .map(|j| results[candidates[j]].name.as_str())
        .collect();
    let recommended = candidates
        .iter()
        .copied()
        .filter(|&i| results[i].role != "reference" && points[i].error <= opts.tolerance)
        .min_by(|&a, &b| {
            let wall = |i: usize| results[i].wall_s.unwrap_or(f64::INFINITY);
            wall(a).total_cmp(&wall(b))
        });
    let speed_up = |i: usize| Some(written?.wall_s? / results[i].wall_s?);
    // How converged the reference is: each knob's two finest values, and its observed order.
    let convergence: Vec<Value> = knobs
        .iter()
        .enumerate()
        .flat_map(|(k, knob)| {
            FIGURES.iter().filter_map(move |(figure, _)| {
                let n = knob.values.len();
                let at = |i: usize| {
                    results
                        .iter()
                        .find(|r| r.name == format!("k{k}-{i}"))
                        .and_then(|r| r.figure(figure))
                };
                let finest = at(n - 1)?;
                let change = n
                    .checked_sub(2)
                    .and_then(at)
                    .map(|f| ((f - finest) / finest).abs());
                Some(json!({
                    "knob": knob.key,
                    "model_knob": knob.model,
                    "figure": figure,
                    "change_between_finest_two": change,
                    "converged": change.map(|c| c <= 0.1 * opts.tolerance),
                    "observed_order": observed_order(knob, results, k, figure),
                }))
            })
        })
        .chain(knobs.iter().enumerate().filter_map(|(k, knob)| {
            // The midspan history, for every scene: the change between the knob's two finest
            // values, and the order from the errors of its coarser values against the reference.
            let n = knob.values.len();
            let history = |i: usize| {
                results
                    .iter()
                    .find(|r| r.name == format!("k{k}-{i}"))
                    .and_then(|r| r.history.as_ref())
            };
            let against = |a: usize, b: &[(f64, f64)]| history_error(history(a)?, b);
            let finest = history(n.checked_sub(1)?)?;
            let change = n.checked_sub(2).and_then(|i| against(i, finest));
            let reference_history = reference.history.as_ref()?;
            let order = (n >= 3)
                .then(|| {
                    let (e1, e2) = (
                        against(n - 3, reference_history)?,
                        against(n - 2, reference_history)?,
                    );
                    let (h1, h2) = (
                        knob.values[n - 3].parse::<f64>().ok()?,
                        knob.values[n - 2].parse::<f64>().ok()?,
                    );
                    let ratio = (h1 / h2).max(h2 / h1);
                    (e1 > 0.0 && e2 > 0.0 && ratio > 1.0).then(|| (e1 / e2).ln() / ratio.ln())
                })
                .flatten();
            Some(json!({
                "knob": knob.key,
                "model_knob": knob.model,
                "figure": "w_mid history",
                "change_between_finest_two": change,
                "converged": change.map(|c| c <= 0.1 * opts.tolerance),
                "observed_order": order,
            }))
        }))
        .collect();
    let case_json = |r: &Result_| {
        json!({
            "name": r.name,
            "role": r.role,
            "settings": r.values.iter().map(|(k, v)| json!({"key": k, "value": v})).collect::<Vec<_>>(),
            "status": r.status,
            "wall_time_s": r.wall_s,
            "compute_time_s": r.compute_s,
            "figures": r.figures.iter().filter(|(k, _)| FIGURES.iter().any(|(f, m)| f == k || *m == Some(k.as_str()))).map(|(k, v)| (k.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
            "errors": errors(r, reference).into_iter().map(|(k, v)| (k, json!(v))).collect::<serde_json::Map<_, _>>(),
            "worst_error": Some(worst(r, reference, criteria)).filter(|w| w.is_finite()),
            "w_mid_history_error": r.history_error(reference),
            "interface_energy_error": r.interface_energy_error,
            "dem_ledger_residual": r.dem_ledger_residual,
        })
    };
    let report = json!({
        "scene": scene.source,
        "tolerance": opts.tolerance,
        "criteria": if criteria.is_empty() { json!(["w_mid history"]) } else { json!(criteria) },
        "knobs": knobs.iter().map(|k| json!({"key": k.key, "values": k.values, "model_knob": k.model})).collect::<Vec<_>>(),
        "reference": {
            "kind": "finest value of every knob, run (not extrapolated); see convergence",
            "case": case_json(reference),
        },
        "convergence": convergence,
        "cases": results.iter().map(case_json).collect::<Vec<_>>(),
        "pareto": pareto,
        "recommended": recommended.map(|i| json!({
            "case": results[i].name,
            "settings": results[i].values.iter().map(|(k, v)| json!({"key": k, "value": v})).collect::<Vec<_>>(),
            "set": results[i].values.iter().map(|(k, v)| format!("--set {k}={}", sweep::as_toml_value(v))).collect::<Vec<_>>().join(" "),
            "worst_error": points[i].error,
            "speed_up_over_as_written": speed_up(i),
        })),
    });
    let json_path = out.join("accuracy.json");
    std::fs::write(
        &json_path,
        serde_json::to_string_pretty(&report).expect("JSON values serialize"),
    )
    .map_err(io(&json_path))?;

    let mut csv = String::from(
        "case,role,settings,status,wall_time_s,compute_time_s,worst_error,w_mid_history_error,interface_energy_error,dem_ledger_residual\n",
    );
    let cell = |v: Option<f64>| v.map_or_else(String::new, |x| format!("{x}"));
    for r in results {
        let settings: Vec<String> = r.values.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let w = worst(r, reference, criteria);
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{}",
            r.name,
            r.role,
            settings.join(" "),
            r.status.replace(',', ";"),
            cell(r.wall_s),
            cell(r.compute_s),
            cell(w.is_finite().then_some(w)),
            cell(r.history_error(reference)),
            cell(r.interface_energy_error),
            cell(r.dem_ledger_residual),
        );
    }
    let csv_path = out.join("accuracy.csv");
    std::fs::write(&csv_path, csv).map_err(io(&csv_path))?;

    let mut md = format!(
        "# Accuracy of {}\n\nTolerance {} (relative) on {}; errors are against the reference \
         (every knob at its finest value), i.e. discretization errors; every figure's error is in \
         `accuracy.json`. Wall time is the run's loop. Machine-readable: `accuracy.json`, \
         `accuracy.csv`.\n\n",
        scene.source,
        opts.tolerance,
        if criteria.is_empty() {
            "the midspan history".to_string()
        } else {
            criteria.join(", ")
        }
    );
    match recommended {
        Some(i) => {
            let _ = writeln!(
                md,
                "**Recommended**: `{}` ({}), worst error {:.2e}, speed-up over the scene as \
                 written {}.\n",
                results[i].name,
                results[i]
                    .values
                    .iter()
                    .map(|(k, v)| format!("--set {k}={}", sweep::as_toml_value(v)))
                    .collect::<Vec<_>>()
                    .join(" "),
                points[i].error,
                speed_up(i).map_or_else(|| "?".into(), |s| format!("{s:.2}x")),
            );
        }
        None => md.push_str("**No case is within the tolerance** besides the reference.\n\n"),
    }
    md.push_str("| case | settings | status | wall s | worst error | w_mid history error | interface energy error | DEM ledger residual |\n|---|---|---|---|---|---|---|---|\n");
    let num = |v: Option<f64>| v.map_or_else(|| "-".into(), |x| format!("{x:.3e}"));
    for r in results {
        let settings: Vec<String> = r.values.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let w = worst(r, reference, criteria);
        let _ = writeln!(
            md,
            "| {}{} | {} | {} | {} | {} | {} | {} | {} |",
            r.name,
            if pareto.contains(&r.name.as_str()) {
                " (front)"
            } else {
                ""
            },
            settings.join(" "),
            r.status,
            num(r.wall_s),
            num(w.is_finite().then_some(w)),
            num(r.history_error(reference)),
            num(r.interface_energy_error),
            num(r.dem_ledger_residual),
        );
    }
    md.push_str("\n## Convergence of the reference, per knob\n\n| knob | figure | change between its two finest values | observed order |\n|---|---|---|---|\n");
    for c in report["convergence"].as_array().into_iter().flatten() {
        let _ = writeln!(
            md,
            "| {}{} | {} | {} | {} |",
            c["knob"].as_str().unwrap_or(""),
            if c["model_knob"] == true {
                " (model knob)"
            } else {
                ""
            },
            c["figure"].as_str().unwrap_or(""),
            num(c["change_between_finest_two"].as_f64()),
            c["observed_order"]
                .as_f64()
                .map_or_else(|| "-".into(), |p| format!("{p:.2}")),
        );
    }
    md.push_str(&work_precision_plots(
        results,
        &points,
        &candidates,
        criteria,
        opts.tolerance,
        [
            written.map(|w| w.name.as_str()),
            recommended.map(|i| results[i].name.as_str()),
        ],
        scene.duration,
        out,
    ));
    let md_path = out.join("accuracy.md");
    std::fs::write(&md_path, md).map_err(io(&md_path))?;
    Ok(md_path)
}

/// The work-precision plots, one for the worst error and one per figure with errors (throughput,
/// simulated seconds per wall second, against the error; Pareto front; the tolerance where the
/// figure is judged; the scene as written and the recommendation marked); returns the report's
/// lines that show them.
#[allow(clippy::too_many_arguments)]
fn work_precision_plots(
    results: &[Result_],
    worst_points: &[FrontPoint],
    candidates: &[usize],
    criteria: &[String],
    tolerance: f64,
    [written, recommended]: [Option<&str>; 2],
    duration: f64,
    out: &Path,
) -> String {
    let reference = results
        .iter()
        .find(|r| r.role == "reference")
        .expect("a reference case");
    let marked: Vec<(String, String)> = [(written, "as written"), (recommended, "recommended")]
        .into_iter()
        .filter_map(|(name, what)| Some((name?.to_string(), what.to_string())))
        .collect();
    let mut figures: Vec<(String, String, Vec<FrontPoint>)> = vec![(
        "worst".into(),
        "worst relative error of the judged figures".into(),
        candidates
            .iter()
            .map(|&i| worst_points[i].clone())
            .collect(),
    )];
    for name in FIGURES
        .iter()
        .map(|(f, _)| *f)
        .chain([HISTORY, ENERGY, LEDGER])
    {
        let points: Vec<FrontPoint> = results
            .iter()
            .filter(|r| r.ok() && r.role != "reference")
            .filter_map(|r| {
                Some(FrontPoint {
                    label: r.name.clone(),
                    error: error_of(r, reference, name)?,
                    throughput: duration / r.wall_s?,
                })
            })
            .collect();
        if points.iter().any(|p| p.error > 0.0 && p.error.is_finite()) {
            figures.push((name.to_string(), format!("{name} error"), points));
        }
    }
    let mut md = String::from("\n## Work-precision plots\n\n");
    for (name, x_label, points) in figures {
        let judged = name == "worst" || criteria.contains(&name);
        let front = SpeedErrorFront {
            title: format!("Throughput against the {x_label}"),
            x_label,
            y_label: "simulated s per wall s".into(),
            points,
            tolerance: judged.then_some(tolerance),
            marked: marked.clone(),
        };
        let stem = out.join("plots").join(format!("accuracy_{name}"));
        match plot::speed_error_front(&front, &stem) {
            Ok(_) => {
                let _ = writeln!(md, "![{name}](plots/accuracy_{name}.png)\n");
            }
            Err(e) => {
                let _ = writeln!(md, "({name}: {e})\n");
            }
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_history_error_of_a_copy_is_zero_and_of_a_scaled_copy_its_scale() {
        let r: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64 * 0.01, (i as f64 * 0.1).sin()))
            .collect();
        assert!(history_error(&r, &r).unwrap() < 1e-15);
        let scaled: Vec<(f64, f64)> = r.iter().map(|(t, w)| (*t, 1.01 * w)).collect();
        assert!((history_error(&scaled, &r).unwrap() - 0.01).abs() < 1e-12);
        // Coarser rows are compared with the reference interpolated between its rows.
        let coarse: Vec<(f64, f64)> = r.iter().step_by(3).copied().collect();
        assert!(history_error(&coarse, &r).unwrap() < 1e-12);
    }

    #[test]
    fn the_ledger_residual_is_the_ledger_change_over_the_energy_it_books() {
        let head = "t,dem.kinetic_energy,dem.stored_energy,dem.dissipated_energy,dem.gravity_work,dem.boundary_work";
        // A layer falling: gravity's work goes into kinetic energy and dissipation, exactly.
        let closed = Table::parse(&format!("{head}\n0,0,1,0,0,0\n1,2,1,1,3,0\n2,5,1,2,6,1\n"));
        assert_eq!(ledger_residual(&closed), Some(0.0));
        // The same with 0.15 J too much kinetic energy at the end: 0.15 of the 15.15 J booked.
        let leaky = Table::parse(&format!(
            "{head}\n0,0,1,0,0,0\n1,2,1,1,3,0\n2,5.15,1,2,6,1\n"
        ));
        let r = ledger_residual(&leaky).unwrap();
        assert!((r - 0.15 / 15.15).abs() < 1e-12, "{r}");
        assert_eq!(ledger_residual(&Table::parse("t,beam.w_mid\n0,0\n")), None);
    }

    /// Each study is judged by its own figure; the forced vibration by its first sweep's
    /// resonance, which the study writes as a number (the sweeps' list is no figure to judge).
    #[test]
    fn each_study_is_judged_by_its_own_figure() {
        for (name, figure) in [
            ("gleb-settle", "static_deflection_m"),
            ("gleb-bending", "bending_stiffness_n_per_m"),
            ("gleb-free-vibration", "first_frequency_hz"),
            (
                "gleb-forced-vibration",
                "first_sweep_resonance_frequency_hz",
            ),
        ] {
            let scene = Scene::load(name, &[]).unwrap();
            assert_eq!(
                criterion_figures(&scene),
                vec![figure.to_string()],
                "{name}"
            );
            assert!(FIGURES.iter().any(|(f, _)| *f == figure));
        }
    }

    #[test]
    fn model_knobs_are_flagged() {
        assert!(Knob::new("dem.contact.normal_stiffness", vec![]).model);
        assert!(!Knob::new("coupling.dt", vec![]).model);
        assert!(!Knob::new("dem.substeps", vec![]).model);
    }

    fn result(name: &str, values: &[(&str, &str)], f: Option<f64>) -> Result_ {
        Result_ {
            name: name.into(),
            role: "one knob",
            values: values
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            status: "ok".into(),
            wall_s: Some(1.0),
            compute_s: None,
            figures: f
                .map(|f| vec![("first_frequency_hz".into(), f)])
                .unwrap_or_default(),
            interface_energy_error: None,
            dem_ledger_residual: None,
            history: None,
        }
    }

    /// A second-order knob: f(h) = 10 + h^2 on h = 4, 2, 1 gives order 2.
    #[test]
    fn the_observed_order_of_a_second_order_knob_is_two() {
        let knob = Knob::new("coupling.dt", vec!["4".into(), "2".into(), "1".into()]);
        let results: Vec<Result_> = [4.0f64, 2.0, 1.0]
            .iter()
            .enumerate()
            .map(|(i, h)| result(&format!("k0-{i}"), &[], Some(10.0 + h * h)))
            .collect();
        let p = observed_order(&knob, &results, 0, "first_frequency_hz").unwrap();
        assert!((p - 2.0).abs() < 1e-12, "{p}");
    }

    #[test]
    fn a_failed_case_has_no_finite_error() {
        let reference = result("reference", &[], Some(10.0));
        let mut bad = result("k0-0", &[], Some(10.0));
        bad.status = "unstable".into();
        assert!(worst(&bad, &reference, &[]).is_infinite());
        let good = result("k0-1", &[], Some(10.1));
        assert!((worst(&good, &reference, &[]) - 0.01).abs() < 1e-12);
    }
}
