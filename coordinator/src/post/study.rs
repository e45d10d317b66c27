//! The paper's experiments: what a scene's `[study]` measures, computed from a finished run.
//!
//! Every study starts with the layer settling on the beam under gravity until `settle_time`.
//! Then:
//! - `settle`: the static deflection against a uniformly loaded beam carrying the same weight,
//!   corrected by the share of the weight the side walls carry (friction on the walls, Janssen);
//! - `bending`: a slow push-up force at midspan; force against the midspan deflection gained
//!   since the settled state, against the bare beam's stiffness;
//! - `free-vibration`: the layer-loaded beam is released from a push-up at `release_time`; its
//!   first frequency (spectrum and fitted damped sine) against the mass-loaded beam: the beam
//!   with the layer's mass per length added and no stiffness from the layer.
//!
//! - `forced-vibration`: a stepped-sine point load sweeps across the first resonance at one or
//!   more drive amplitudes; the steady amplitude and lag at each step (`resonance.csv`) and the
//!   resonance of each sweep against the mass-loaded beam (`post::resonance`).
//!
//! The beam closed forms come from our FEM model of the scene's `[beam]` (static and modal
//! analyses), so they hold for any supports and mesh the scene chooses; the mass-loaded
//! frequency is the beam solver's own when it can compute one ([`OwnFrequency`]).

use std::path::Path;

use fem_solver::config::{BeamConfig, LoadConfig};
use fem_solver::{Beam, loads, static_analysis};
use serde::Deserialize;
use serde_json::{Value, json};

use super::table::Table;
use crate::output::participant_figures;
use crate::post::signal;
use crate::post::{arches, resonance};
use crate::registry::{applied_point_load, first_frequency};
use crate::scene::{CouplingConfig, CouplingScheme};

/// `[study]`: which experiment the scene is, and its phases.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Study {
    /// The layer settles on the beam.
    Settle {
        /// End of the settling phase, s.
        settle_time: f64,
    },
    /// Quasi-static bending by the scene's midspan point loads.
    Bending {
        /// End of the settling phase (the load starts after it), s.
        settle_time: f64,
    },
    /// Free vibration after the push-up load is removed.
    FreeVibration {
        /// End of the settling phase, s.
        settle_time: f64,
        /// When the push-up is removed, s.
        release_time: f64,
    },
    /// Forced vibration: a stepped-sine point load sweeps across the first resonance.
    ForcedVibration {
        /// End of the settling phase (the drive starts after it), s.
        settle_time: f64,
        /// The fraction of each dwell analysed, at its end (default 0.5): the rest lets the
        /// transient of the frequency step decay.
        #[serde(default = "half")]
        window: f64,
    },
}

fn half() -> f64 {
    0.5
}

impl Study {
    /// The study's name.
    pub fn name(&self) -> &'static str {
        match self {
            Study::Settle { .. } => "settle",
            Study::Bending { .. } => "bending",
            Study::FreeVibration { .. } => "free-vibration",
            Study::ForcedVibration { .. } => "forced-vibration",
        }
    }

    /// The settling time.
    pub fn settle_time(&self) -> f64 {
        match self {
            Study::Settle { settle_time }
            | Study::Bending { settle_time }
            | Study::FreeVibration { settle_time, .. }
            | Study::ForcedVibration { settle_time, .. } => *settle_time,
        }
    }
}

fn mean_over(t: &[f64], y: &[f64], lo: f64, hi: f64) -> Option<f64> {
    let v: Vec<f64> = t
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= lo && **t <= hi)
        .map(|(_, y)| *y)
        .collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn value_at(t: &[f64], y: &[f64], at: f64) -> Option<f64> {
    let i = t.iter().position(|s| *s >= at)?;
    Some(y[i])
}

/// Midspan deflection of the scene's beam under a uniform load `q` (N/m, +up) alone.
fn uniform_load_deflection(beam: &BeamConfig, q: f64) -> Result<f64, String> {
    let mut cfg = beam.clone();
    cfg.loads.clear();
    let b = Beam::new(&cfg).map_err(|e| e.to_string())?;
    let mut f = vec![0.0; b.dof_count()];
    loads::add_distributed(&b, 0.0, b.length(), 0.0, q, &mut f);
    let d = static_analysis::solve(&b, &f).map_err(|e| e.to_string())?;
    Ok(b.centreline(0.5 * b.length(), &d)[1])
}

/// Stiffness `P / w` of the bare beam for a point load at `x`, N/m.
fn point_load_stiffness(beam: &BeamConfig, x: f64) -> Result<f64, String> {
    let mut cfg = beam.clone();
    cfg.loads.clear();
    let b = Beam::new(&cfg).map_err(|e| e.to_string())?;
    let mut f = vec![0.0; b.dof_count()];
    loads::add_point(&b, x, 0.0, 1.0, 0.0, &mut f);
    let d = static_analysis::solve(&b, &f).map_err(|e| e.to_string())?;
    Ok(1.0 / b.centreline(x, &d)[1])
}

/// The keys of `[beam]` that describe the strip itself, which another beam solver shares with
/// fem-solver's (the documented strip of docs/protocol.md).
const STRIP_KEYS: [&str; 9] = [
    "length",
    "width",
    "thickness",
    "youngs_modulus",
    "density",
    "ends",
    "origin",
    "added_mass_per_length",
    "loads",
];

/// The finite element model of the scene's strip, for the beam closed forms whichever beam ran:
/// `[beam]` as fem-solver reads it, or, when another solver's keys are in it, the strip keys on
/// a 100-element mesh (then with a note saying so, the second value).
fn reference_beam(table: &toml::Table) -> Result<(BeamConfig, Option<String>), String> {
    if let Ok((beam, _)) = fem_solver::coupled_scene::beam_tables("scene.toml", table) {
        return Ok((beam, None));
    }
    let own = table
        .get("beam")
        .and_then(toml::Value::as_table)
        .ok_or("the study needs the strip in [beam]")?;
    let mut strip: toml::Table = own
        .iter()
        .filter(|(k, _)| STRIP_KEYS.contains(&k.as_str()))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    strip.insert("elements".into(), toml::Value::Integer(100));
    let mut scene = toml::Table::new();
    scene.insert("beam".into(), toml::Value::Table(strip));
    let (beam, _) = fem_solver::coupled_scene::beam_tables("scene.toml", &scene)
        .map_err(|e| format!("the study's beam closed forms need the strip in [beam]: {e}"))?;
    Ok((
        beam,
        Some(
            "fem-solver's model of the strip in [beam] (its documented keys), 100 elements".into(),
        ),
    ))
}

/// A beam that computes its own first bending frequency with a mass per length added (a
/// registered solver's `mass_loaded_hz`): the free-vibration study's prediction is then its own.
pub struct OwnFrequency<'a> {
    /// The beam solver's name, for `mass_loaded_reference`.
    pub name: &'a str,
    /// Its first bending frequency with this many kg/m added, Hz.
    pub hz: &'a dyn Fn(f64) -> Result<f64, String>,
}

/// Compute the study's figures from the run in `dir`; `table` is the resolved scene; `own` the
/// beam's own mass-loaded frequency, when it can compute one; `force_lag` when its integrator
/// takes the window-averaged force (registry `Facts::force_lag`), when it says.
pub fn figures(
    study: &Study,
    table: &toml::Table,
    dir: &Path,
    own: Option<OwnFrequency>,
    force_lag: Option<f64>,
) -> Result<Value, String> {
    let (beam, reference) = reference_beam(table)?;
    let g = table
        .get("gravity")
        .and_then(|v| v.as_array())
        .and_then(|a| a.get(1))
        .and_then(toml::Value::as_float)
        .unwrap_or(-9.81);
    let dem = participant_figures(dir, "dem").unwrap_or(Value::Null);
    let layer_mass = dem["total_mass"]
        .as_f64()
        .ok_or("dem.json lacks total_mass")?;
    let weight = layer_mass * g.abs();
    let length = beam.length;
    let s = Table::read(&dir.join("timeseries.csv")).map_err(|e| format!("timeseries.csv: {e}"))?;
    let t = s.numbers("t").ok_or("no column t")?;
    let w = s.numbers("beam.w_mid").ok_or("no column beam.w_mid")?;
    let walls_fy = s.sum_of(|n| n.starts_with("dem.wall") && n.ends_with("_fy"));
    let settle = study.settle_time();
    let (lo, hi) = (0.8 * settle, settle);
    let mut out = serde_json::Map::new();
    out.insert("study".into(), json!(study.name()));
    if let Some(r) = reference {
        out.insert("beam_reference".into(), json!(r));
    }
    out.insert("layer_mass_kg".into(), json!(layer_mass));
    out.insert(
        "layer_mass_per_length_kg_per_m".into(),
        json!(layer_mass / length),
    );
    out.insert(
        "beam_mass_per_length_kg_per_m".into(),
        json!(beam_mass_per_length(&beam)),
    );

    // The settled state (every study has one).
    let w_settled = mean_over(&t, &w, lo, hi).ok_or("the run ended before the settling did")?;
    let wall_fy = mean_over(&t, &walls_fy, lo, hi).unwrap_or(0.0);
    let wall_fraction = -wall_fy / weight;
    let impulse = s.numbers("impulse_to_beam_y");
    let beam_fraction = impulse.and_then(|i| {
        let (a, b) = (value_at(&t, &i, lo)?, value_at(&t, &i, hi)?);
        Some(-(b - a) / (hi - lo) / weight)
    });
    let frames = arches::frames(dir);
    let thrust = wall_thrust(&s);
    if matches!(study, Study::Settle { .. } | Study::Bending { .. }) {
        settled_arches(&frames, &t, &thrust, (lo, hi), &mut out);
    }
    out.insert("static_deflection_m".into(), json!(w_settled));
    out.insert("wall_load_fraction".into(), json!(wall_fraction));
    out.insert("beam_load_fraction".into(), json!(beam_fraction));

    match study {
        Study::Settle { .. } => {
            let uniform = uniform_load_deflection(&beam, -weight / length)?;
            let corrected = uniform * (1.0 - wall_fraction);
            out.insert("uniform_load_deflection_m".into(), json!(uniform));
            out.insert("corrected_uniform_deflection_m".into(), json!(corrected));
            out.insert("deflection_ratio".into(), json!(w_settled / corrected));
        }
        Study::Bending { .. } => {
            let x_load = beam
                .loads
                .iter()
                .find_map(|l| match l {
                    LoadConfig::Point { x, .. } => Some(*x),
                    _ => None,
                })
                .ok_or("the bending study needs a point load in [[beam.loads]]")?;
            let bare = point_load_stiffness(&beam, x_load)?;
            let (mut dw, mut p, mut tp) = (Vec::new(), Vec::new(), Vec::new());
            for (ti, wi) in t.iter().zip(&w) {
                if *ti > settle {
                    dw.push(wi - w_settled);
                    p.push(applied_point_load(&beam.loads, *ti));
                    tp.push(*ti);
                }
            }
            out.insert("bare_beam_stiffness_n_per_m".into(), json!(bare));
            if let Some(cycle) = signal::load_cycle(&dw, &p) {
                let turn = cycle.turning_point;
                let loading = signal::stiffness_fit(&dw[..=turn], &p[..=turn]);
                let unloading = signal::stiffness_fit(&dw[turn..], &p[turn..]);
                let k = loading.map(|f| f.slope);
                out.insert("bending_stiffness_n_per_m".into(), json!(k));
                out.insert(
                    "bending_stiffness_r_squared".into(),
                    json!(loading.map(|f| f.r_squared)),
                );
                out.insert(
                    "unloading_stiffness_n_per_m".into(),
                    json!(unloading.map(|f| f.slope)),
                );
                out.insert("stiffness_ratio".into(), json!(k.map(|k| k / bare)));
                out.insert("peak_load_n".into(), json!(p[turn]));
                out.insert("peak_deflection_m".into(), json!(dw[turn]));
                out.insert("cycle_work_j".into(), json!(cycle.net_work));
                let peak = Peak {
                    t: tp[turn],
                    load: p[turn],
                };
                peak_arches(&frames, &beam.loads, peak, &s, &thrust, weight, &mut out);
            }
        }
        Study::FreeVibration { release_time, .. } => {
            let (bare, loaded) = mass_loaded(own.as_ref(), &beam, layer_mass / length, &mut out)?;
            coupling_damping(table, &beam, layer_mass, loaded, force_lag, &mut out);
            // Skip the first few samples after the release: the load drops within one step.
            let start = release_time + 2.0 * (t.get(1).copied().unwrap_or(0.0) - t[0]).abs();
            let (mut tv, mut wv): (Vec<f64>, Vec<f64>) = t
                .iter()
                .zip(&w)
                .filter(|(ti, _)| **ti > start)
                .map(|(a, b)| (*a, *b))
                .unzip();
            // The run's last row falls off the output grid when the output interval is not a
            // multiple of the coupling step; the spectrum and the fit need the grid.
            let on_grid = signal::uniform_prefix(&tv);
            tv.truncate(on_grid);
            wv.truncate(on_grid);
            if tv.len() < 16 {
                return Err("too few samples after the release to measure a frequency".into());
            }
            let dt = (tv[tv.len() - 1] - tv[0]) / (tv.len() - 1) as f64;
            let spectrum = signal::spectrum(&wv, dt, 8);
            let peak = signal::peak(&spectrum, Some((0.2 * loaded, 5.0 * bare)));
            out.insert(
                "spectral_peak_hz".into(),
                json!(peak.map(|p| p.frequency_hz)),
            );
            match signal::fit_damped_sine(&tv, &wv) {
                Ok(fit) => {
                    out.insert("first_frequency_hz".into(), json!(fit.frequency_hz));
                    out.insert("damping_ratio".into(), json!(fit.damping_ratio));
                    out.insert("fit_rms_residual_m".into(), json!(fit.rms_residual));
                    out.insert("fit_amplitude_m".into(), json!(fit.amplitude));
                    out.insert("frequency_ratio".into(), json!(fit.frequency_hz / loaded));
                }
                Err(e) => {
                    out.insert("fit_error".into(), json!(format!("{e:?}")));
                    if let Some(p) = peak {
                        out.insert("first_frequency_hz".into(), json!(p.frequency_hz));
                        out.insert("frequency_ratio".into(), json!(p.frequency_hz / loaded));
                    }
                }
            }
        }
        Study::ForcedVibration { window, .. } => {
            if !(*window > 0.0 && *window <= 1.0) {
                return Err(format!("study.window must lie in (0, 1], got {window}"));
            }
            let (_, loaded) = mass_loaded(own.as_ref(), &beam, layer_mass / length, &mut out)?;
            resonance::figures(&beam.loads, dir, *window, loaded, g, &mut out)?;
            coupling_damping(table, &beam, layer_mass, loaded, force_lag, &mut out);
        }
    }
    Ok(Value::Object(out))
}

/// The first bending frequency of the bare beam and of the beam with `added` kg/m, the
/// vibration studies' predictions (`bare_beam_frequency_hz`, `mass_loaded_frequency_hz`, and
/// `mass_loaded_reference` saying whose): the beam solver's own when it can compute them, else
/// fem-solver's modal analysis of the strip. Returns the two, bare first.
fn mass_loaded(
    own: Option<&OwnFrequency>,
    beam: &BeamConfig,
    added: f64,
    out: &mut serde_json::Map<String, Value>,
) -> Result<(f64, f64), String> {
    let (bare, loaded, reference) = match own {
        Some(m) => (
            (m.hz)(0.0)?,
            (m.hz)(added)?,
            format!("{}'s own model of [beam]", m.name),
        ),
        None => (
            first_frequency(beam, 0.0)?,
            first_frequency(beam, added)?,
            "fem-solver's modal analysis of the strip in [beam]: the beam that ran cannot \
             compute its own"
                .to_string(),
        ),
    };
    out.insert("bare_beam_frequency_hz".into(), json!(bare));
    out.insert("mass_loaded_frequency_hz".into(), json!(loaded));
    out.insert("mass_loaded_reference".into(), json!(reference));
    Ok((bare, loaded))
}

/// By how many windows the force the beam integrates lags the layer's motion under `scheme`:
/// the exchange's own delay (serial beam first and parallel hand the beam the force of the window
/// before: one; the implicit scheme and DEM first hand over the same window's: none) plus the
/// beam's `force_lag`, the time after the window's middle at which its integrator takes the
/// window-averaged force (registry `Facts::force_lag`: 1/2 for generalized-alpha at `rho_inf` =
/// 0). Measured on the dummies' global mode for every scheme (`tests/tests/staggered_growth.rs`).
pub fn coupling_delay_windows(scheme: CouplingScheme, force_lag: f64) -> f64 {
    let exchange = match scheme {
        CouplingScheme::SerialBeamFirst | CouplingScheme::Parallel => 1.0,
        CouplingScheme::Implicit | CouplingScheme::SerialDemFirst => 0.0,
    };
    exchange + force_lag
}

/// The coupling's damping of the mass-loaded mode (`coupling_damping_ratio`) and what it rests
/// on. A layer riding on the beam pushes with `-m a`; handed over `tau` late it pushes with
/// `-m a(t - tau) = -m a + m tau da/dt`, at the mode's frequency `omega` a dashpot
/// `m omega^2 tau`: a damping ratio `(m / (m + M)) omega tau / 2` (`share` = m / (m + M), the
/// layer's share of the moving mass), `tau` = [`coupling_delay_windows`] times `dt`. It is first
/// order in the step and adds to the layer's own dissipation, so a resonance peak and a fitted
/// damping ratio read it too (docs/report.md, "How wrong these figures are"). `None` when the
/// beam solver does not say when it takes the window's force (an outside executable).
fn coupling_damping_of(
    table: &toml::Table,
    share: f64,
    frequency_hz: f64,
    force_lag: Option<f64>,
) -> (Option<f64>, String) {
    let coupling = table
        .get("coupling")
        .cloned()
        .and_then(|c| CouplingConfig::deserialize(c).ok());
    let Some(CouplingConfig { scheme, dt, .. }) = coupling else {
        return (None, "the scene's [coupling] could not be read".into());
    };
    let name = scheme.name();
    let Some(lag) = force_lag else {
        return (
            None,
            format!(
                "not known: the beam solver does not say when its integrator takes the window's \
                 force ({name}, dt = {dt:e} s)"
            ),
        );
    };
    let windows = coupling_delay_windows(scheme, lag);
    let exchange = coupling_delay_windows(scheme, 0.0);
    (
        Some(share * std::f64::consts::PI * frequency_hz * windows * dt),
        format!(
            "(m / (m + M)) omega tau / 2 at the mass-loaded frequency, m / (m + M) = {share:.3}, \
             tau = {windows} dt = {:e} s: {name} hands the beam the force of {} and the beam \
             takes the window-averaged force {lag} of a window after its middle",
            windows * dt,
            if exchange > 0.0 {
                "the window before"
            } else {
                "the same window"
            }
        ),
    )
}

/// `coupling_damping_ratio` and `coupling_damping_reference` of the run: what the scheme adds to
/// the damping of the mode at `frequency_hz` (the mass-loaded beam's), with `layer_mass` on it.
fn coupling_damping(
    table: &toml::Table,
    beam: &BeamConfig,
    layer_mass: f64,
    frequency_hz: f64,
    force_lag: Option<f64>,
    out: &mut serde_json::Map<String, Value>,
) {
    let beam_mass = beam_mass_per_length(beam) * beam.length;
    let share = layer_mass / (layer_mass + beam_mass);
    let (zeta, why) = coupling_damping_of(table, share, frequency_hz, force_lag);
    out.insert("coupling_damping_ratio".into(), json!(zeta));
    out.insert("coupling_damping_reference".into(), json!(why));
}

/// The walls' horizontal thrust per row, N: the mean over walls of `|F_x|` (the time series'
/// `dem.wall<i>_fx`, the force the disks exert on wall i); empty without wall columns.
fn wall_thrust(s: &Table) -> Vec<f64> {
    let columns: Vec<Vec<f64>> = s
        .columns
        .iter()
        .filter(|n| n.starts_with("dem.wall") && n.ends_with("_fx"))
        .filter_map(|n| s.numbers(n))
        .collect();
    let Some(first) = columns.first() else {
        return Vec::new();
    };
    (0..first.len())
        .map(|i| columns.iter().map(|c| c[i].abs()).sum::<f64>() / columns.len() as f64)
        .collect()
}

/// Mean and standard deviation of `y` where `keep(t)` holds.
fn mean_std(t: &[f64], y: &[f64], keep: impl Fn(f64) -> bool) -> Option<(f64, f64)> {
    let v: Vec<f64> = t
        .iter()
        .zip(y)
        .filter(|(t, _)| keep(**t))
        .map(|(_, y)| *y)
        .collect();
    if v.is_empty() {
        return None;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|y| (y - m).powi(2)).sum::<f64>() / v.len() as f64;
    Some((m, var.sqrt()))
}

/// The settled arch measure: the mean over the frames in the settled window (the last fifth of
/// the settling), else the last frame before its end. Its error is the larger of the contacts'
/// standard error and the frames' standard error of the mean: the packing still creeps.
fn settled_arches(
    frames: &[(u64, f64, arches::Arches)],
    t: &[f64],
    thrust: &[f64],
    (lo, hi): (f64, f64),
    out: &mut serde_json::Map<String, Value>,
) {
    let mut picked: Vec<&arches::Arches> = frames
        .iter()
        .filter(|f| f.1 >= lo && f.1 <= hi)
        .map(|f| &f.2)
        .collect();
    if picked.is_empty()
        && let Some(last) = frames.iter().rev().find(|f| f.1 <= hi)
    {
        picked.push(&last.2);
    }
    if !picked.is_empty() {
        let n = picked.len() as f64;
        let mean = picked.iter().map(|a| a.arch_index).sum::<f64>() / n;
        let contact_error = picked.iter().map(|a| a.arch_index_error).sum::<f64>() / n;
        let frame_error = if picked.len() > 1 {
            let var = picked
                .iter()
                .map(|a| (a.arch_index - mean).powi(2))
                .sum::<f64>()
                / (n - 1.0);
            (var / n).sqrt()
        } else {
            0.0
        };
        out.insert("arch_index_settled".into(), json!(mean));
        out.insert(
            "arch_index_settled_error".into(),
            json!(contact_error.max(frame_error)),
        );
        out.insert("arch_index_settled_frames".into(), json!(picked.len()));
        let shares: Vec<f64> = picked.iter().filter_map(|a| a.beam_middle_share).collect();
        if !shares.is_empty() {
            let m = shares.iter().sum::<f64>() / shares.len() as f64;
            let spread = shares.iter().map(|s| (s - m).abs()).fold(0.0, f64::max);
            out.insert("beam_middle_share_settled".into(), json!(m));
            out.insert("beam_middle_share_settled_error".into(), json!(spread));
        }
    }
    if let Some((m, sd)) = mean_std(t, thrust, |ti| ti >= lo && ti <= hi) {
        out.insert("wall_thrust_settled_n".into(), json!(m));
        out.insert("wall_thrust_settled_error_n".into(), json!(sd));
    }
}

/// The turning point of a push-up: its time and load.
#[derive(Debug, Clone, Copy)]
struct Peak {
    t: f64,
    load: f64,
}

/// The arch measure at the peak push-up (the frame nearest the turning point, with its time and
/// load), its change from the settled state, and the walls' thrust and vertical share while the
/// load is within 5 % of its peak (their spread there is the error).
fn peak_arches(
    frames: &[(u64, f64, arches::Arches)],
    loads: &[LoadConfig],
    peak: Peak,
    s: &Table,
    thrust: &[f64],
    weight: f64,
    out: &mut serde_json::Map<String, Value>,
) {
    if let Some((_, tf, a)) = frames
        .iter()
        .min_by(|x, y| (x.1 - peak.t).abs().total_cmp(&(y.1 - peak.t).abs()))
    {
        out.insert("arch_index_peak".into(), json!(a.arch_index));
        out.insert("arch_index_peak_error".into(), json!(a.arch_index_error));
        out.insert("arch_index_peak_time_s".into(), json!(tf));
        out.insert(
            "arch_index_peak_load_n".into(),
            json!(applied_point_load(loads, *tf)),
        );
        out.insert("beam_middle_share_peak".into(), json!(a.beam_middle_share));
        if let (Some(settled), Some(e0)) = (
            out.get("arch_index_settled").and_then(Value::as_f64),
            out.get("arch_index_settled_error").and_then(Value::as_f64),
        ) {
            out.insert("arch_reversal".into(), json!(a.arch_index - settled));
            out.insert(
                "arch_reversal_error".into(),
                json!(e0.hypot(a.arch_index_error)),
            );
        }
    }
    let Some(t) = s.numbers("t") else { return };
    let near_peak = |ti: f64| {
        let p = applied_point_load(loads, ti);
        ti > peak.t - 1.0 && p.abs() >= 0.95 * peak.load.abs() && peak.load != 0.0
    };
    if let Some((m, sd)) = mean_std(&t, thrust, near_peak) {
        out.insert("wall_thrust_peak_n".into(), json!(m));
        out.insert("wall_thrust_peak_error_n".into(), json!(sd));
    }
    let walls_fy = s.sum_of(|n| n.starts_with("dem.wall") && n.ends_with("_fy"));
    let share: Vec<f64> = walls_fy.iter().map(|f| -f / weight).collect();
    if let Some((m, sd)) = mean_std(&t, &share, near_peak) {
        out.insert("wall_load_fraction_peak".into(), json!(m));
        out.insert("wall_load_fraction_peak_error".into(), json!(sd));
    }
}

fn beam_mass_per_length(beam: &BeamConfig) -> f64 {
    beam.density * beam.width * beam.thickness + beam.added_mass_per_length
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(extra: &str) -> toml::Table {
        format!("{}elements = 40\n{extra}", fem_solver::reference_strip!())
            .parse()
            .unwrap()
    }

    #[test]
    fn the_reference_beam_is_fem_solvers_table_when_it_reads_it() {
        let (beam, note) = reference_beam(&scene("scheme = \"newmark\"\n")).unwrap();
        assert_eq!(beam.elements, 40);
        assert!(note.is_none());
    }

    /// Another solver's keys in `[beam]` (the Python example's `modes`): the strip alone, on 100
    /// elements, said so; a strip without its ends is still an error naming the key.
    #[test]
    fn another_beams_table_gives_its_strip_and_says_so() {
        let (beam, note) = reference_beam(&scene("modes = 8\nvertices = 21\n")).unwrap();
        assert_eq!(beam.elements, 100);
        assert_eq!(beam.length, 0.5);
        assert!(note.unwrap().contains("100 elements"));
        let mut no_ends = scene("modes = 8\n");
        no_ends["beam"].as_table_mut().unwrap().remove("ends");
        let e = reference_beam(&no_ends).unwrap_err();
        assert!(e.contains("beam.ends"), "{e}");
    }

    /// The forced study's coupling damping: the exchange's window plus the beam's lag, for the
    /// gleb scenes' strip (generalized-alpha at rho_inf = 0: half a window); none known for a beam
    /// that does not say.
    #[test]
    fn the_coupling_damping_counts_the_exchange_and_the_beams_force_lag() {
        let with = |scheme: &str| -> toml::Table {
            format!("[coupling]\ndt = 1.5e-4\nscheme = \"{scheme}\"\n")
                .parse()
                .unwrap()
        };
        let unit = 0.88 * std::f64::consts::PI * 44.7 * 1.5e-4;
        for (scheme, windows) in [
            ("serial-beam-first", 1.5),
            ("parallel", 1.5),
            ("implicit", 0.5),
            ("serial-dem-first", 0.5),
        ] {
            let (zeta, why) = coupling_damping_of(&with(scheme), 0.88, 44.7, Some(0.5));
            let zeta = zeta.unwrap();
            assert!(
                (zeta / (windows * unit) - 1.0).abs() < 1e-12,
                "{scheme}: {zeta} ({why})"
            );
            assert!(why.contains(scheme), "{why}");
        }
        let (zeta, _) = coupling_damping_of(&with("implicit"), 0.88, 44.7, Some(0.0));
        assert_eq!(zeta, Some(0.0));
        let (zeta, why) = coupling_damping_of(&with("implicit"), 0.88, 44.7, None);
        assert!(zeta.is_none() && why.contains("not known"), "{why}");
    }
}
