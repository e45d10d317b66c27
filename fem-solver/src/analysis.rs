//! The three analyses of a scene file, each producing the JSON object the `solve` command
//! prints.

use crate::Beam;
use crate::config::{AnalysisKind, SceneFile, SchemeName, StartKind, TransientSettings};
use crate::error::SolveError;
use crate::loads::SceneLoads;
use crate::transient::{Integrator, Scheme};
use crate::{modal, static_analysis};
use interface::scene::FieldError;
use serde_json::{Value, json};

/// A scene that could not be run.
#[derive(Debug, Clone, PartialEq)]
pub enum RunError {
    /// A field is wrong (the path is relative to the file's root: `beam.x`, `analysis.y`).
    Field(FieldError),
    /// The analysis failed.
    Solve(SolveError),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Field(e) => e.fmt(f),
            RunError::Solve(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for RunError {}

impl From<SolveError> for RunError {
    fn from(e: SolveError) -> Self {
        RunError::Solve(e)
    }
}

/// Validate and run `scene`, returning the output object.
pub fn run(scene: &SceneFile) -> Result<Value, RunError> {
    scene.validate().map_err(RunError::Field)?;
    let beam = Beam::new(&scene.beam).map_err(|e| RunError::Field(e.within("beam")))?;
    let probes = &scene.analysis.probes;
    match scene.analysis.kind {
        AnalysisKind::Static => Ok(run_static(&beam, probes)?),
        AnalysisKind::Modal => Ok(run_modal(&beam, probes, scene.analysis.mode_count())?),
        AnalysisKind::Transient => {
            let settings = scene
                .analysis
                .transient()
                .map_err(|e| RunError::Field(e.within("analysis")))?;
            Ok(run_transient(beam, probes, &settings)?)
        }
    }
}

/// Static deflection under the loads' amplitudes (time functions are not applied: a static
/// analysis has no time).
pub fn static_deflection(beam: &Beam) -> Result<Vec<f64>, SolveError> {
    let f = SceneLoads::new(beam).amplitudes();
    static_analysis::solve(beam, &f)
}

/// Largest |w| over the beam, sampled at 16 points per element (w is cubic in each element).
pub fn max_abs_w(beam: &Beam, d: &[f64]) -> f64 {
    let per = 16;
    (0..=beam.elements() * per)
        .map(|k| {
            let x = beam.length() * k as f64 / (beam.elements() * per) as f64;
            beam.centreline(x, d)[1].abs()
        })
        .fold(0.0, f64::max)
}

fn run_static(beam: &Beam, probes: &[f64]) -> Result<Value, SolveError> {
    let d = static_deflection(beam)?;
    let probes: Vec<Value> = probes
        .iter()
        .map(|&x| {
            let [u, w, theta] = beam.centreline(x, &d);
            json!({"x": x, "u": u, "w": w, "theta": theta})
        })
        .collect();
    Ok(json!({
        "analysis": "static",
        "probes": probes,
        "max_abs_w": max_abs_w(beam, &d),
    }))
}

fn run_modal(beam: &Beam, probes: &[f64], count: usize) -> Result<Value, SolveError> {
    let modes = modal::solve(beam, count)?;
    let node_x: Vec<f64> = (0..beam.nodes()).map(|i| beam.node_x(i)).collect();
    let shapes: Vec<Vec<f64>> = modes
        .shapes
        .iter()
        .map(|phi| (0..beam.nodes()).map(|i| phi[3 * i + 1]).collect())
        .collect();
    let probes: Vec<Value> = probes
        .iter()
        .map(|&x| {
            let w: Vec<f64> = modes
                .shapes
                .iter()
                .map(|phi| beam.centreline(x, phi)[1])
                .collect();
            json!({"x": x, "w": w})
        })
        .collect();
    Ok(json!({
        "analysis": "modal",
        "frequencies_hz": modes.frequencies_hz(),
        "families": modes.families.iter().map(|f| f.name()).collect::<Vec<_>>(),
        "solver": modal::solver_name(beam, count),
        "node_x": node_x,
        "mode_shapes_w": shapes,
        "mode_shape_normalization": "phi^T M phi = 1 (kg^-1/2), largest |w| positive",
        "probes": probes,
    }))
}

/// The integrator a scene's settings name.
pub fn scheme(settings: &TransientSettings) -> Scheme {
    match settings.scheme {
        SchemeName::Newmark => Scheme::Newmark,
        SchemeName::GeneralizedAlpha => Scheme::GeneralizedAlpha {
            rho_inf: settings.rho_inf,
        },
        SchemeName::CentralDifference => Scheme::CentralDifference,
    }
}

/// The samples of a transient run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct History {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// `w[p][k]`: deflection at probe `p` at sample `k`, m.
    pub w: Vec<Vec<f64>>,
    /// Kinetic energy, J.
    pub kinetic: Vec<f64>,
    /// Elastic energy, J.
    pub elastic: Vec<f64>,
    /// Cumulative work of the loads, J.
    pub load_work: Vec<f64>,
    /// Cumulative damping dissipation, J.
    pub dissipated: Vec<f64>,
}

/// Integrate `beam` as `settings` say, sampling `probes` every `output_every` steps.
pub fn integrate(
    beam: Beam,
    probes: &[f64],
    settings: &TransientSettings,
) -> Result<History, SolveError> {
    let loads = match settings.start {
        StartKind::Rest => SceneLoads::new(&beam),
        StartKind::Static => SceneLoads::none(&beam),
    };
    let n = beam.dof_count();
    let d0 = match settings.start {
        StartKind::Rest => beam.dofs().prescribed_vector(),
        StartKind::Static => static_deflection(&beam)?,
    };
    let f0 = loads.at(0.0);
    let mut integ = Integrator::new(beam, scheme(settings), 0.0, d0, vec![0.0; n], &f0)?;
    if settings.scheme == SchemeName::CentralDifference {
        let limit = integ.critical_step();
        if settings.dt > limit {
            return Err(SolveError::StepTooLarge {
                dt: settings.dt,
                limit,
            });
        }
    }
    let steps = (settings.duration / settings.dt - 1e-9).ceil() as usize;
    let mut h = History {
        w: vec![Vec::new(); probes.len()],
        ..History::default()
    };
    let (mut work, mut dissipated) = (0.0, 0.0);
    let record = |integ: &Integrator, h: &mut History, work: f64, dissipated: f64| {
        let s = integ.state();
        h.t.push(s.t);
        for (p, &x) in probes.iter().enumerate() {
            h.w[p].push(integ.beam().centreline(x, &s.d)[1]);
        }
        h.kinetic.push(integ.kinetic_energy());
        h.elastic.push(integ.elastic_energy());
        h.load_work.push(work);
        h.dissipated.push(dissipated);
    };
    record(&integ, &mut h, work, dissipated);
    let mut f_start = f0;
    for k in 1..=steps {
        let t1 = k as f64 * settings.dt;
        let f_end = loads.at(t1);
        let w = integ.step(settings.dt, &f_start, &f_end)?;
        work += w.load;
        dissipated += w.damping;
        if k % settings.output_every == 0 {
            record(&integ, &mut h, work, dissipated);
        }
        f_start = f_end;
    }
    Ok(h)
}

fn run_transient(
    beam: Beam,
    probes: &[f64],
    settings: &TransientSettings,
) -> Result<Value, SolveError> {
    let h = integrate(beam, probes, settings)?;
    let probes: Vec<Value> = probes
        .iter()
        .zip(&h.w)
        .map(|(&x, w)| json!({"x": x, "w": w}))
        .collect();
    Ok(json!({
        "analysis": "transient",
        "scheme": scheme(settings).name(),
        "dt": settings.dt,
        "t": h.t,
        "probes": probes,
        "kinetic_energy": h.kinetic,
        "elastic_energy": h.elastic,
        "load_work": h.load_work,
        "damping_dissipation": h.dissipated,
    }))
}
