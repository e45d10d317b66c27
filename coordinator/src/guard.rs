//! The stability guard: a run is physical or it stops and says why.
//!
//! Every coupling step the guard looks at what the coordinator already has, the participants'
//! observables and the interface state, and stops the run (exit status 3) on the first
//! violation, with a diagnosis that names the likely mechanism, its numbers and what to change.
//! It reads observables by their documented names (`docs/coordinator.md`, "Stability guard"),
//! so it works for any participant that declares them and skips, and says it skipped, the
//! checks whose inputs a participant does not provide.
//!
//! The checks, against the system's energy scale `E`, what it was given: the running largest
//! of its initial energy (beam kinetic and elastic, layer kinetic and stored), of the
//! magnitudes of the work of gravity and of the beam's external loads, of the mean force the
//! beam carries times its largest midspan deflection `w_mid`, and of that force times half the
//! layer's height (its potential-energy scale, when the scene's packing gives the height); not
//! its present energy, which an instability inflates:
//! - every observable and every interface value finite;
//! - the interface energy error, the work the boundary did on the layer plus the work the layer
//!   did on the beam (zero for an exact exchange), below `energy_tolerance E`;
//! - the energy created, total energy now less the initial energy, the work of gravity and of
//!   the external loads, plus everything dissipated, below `created_tolerance E`;
//! - the largest disk overlap below `max_overlap_ratio` of the smaller radius.

use serde::Deserialize;
use serde_json::{Value, json};

use crate::implicit::{ImplicitConfig, StepIterations};
use crate::scene::CouplingScheme;
use crate::scheme::InterfaceState;

/// `[guard]`: the thresholds of the stability guard.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuardConfig {
    /// Whether the guard runs (it costs a few comparisons per step).
    pub enabled: bool,
    /// Largest interface energy error, as a fraction of the energy scale: 0.5, half of all the
    /// energy the system was given or holds at rest. The default scene stays below 0.007, the
    /// paper-scene tests below 0.14, the forced vibration's 172 000 steps of drive at 0.39;
    /// the added-mass instability of a layer 50 times the beam's mass passes 0.5 within 10 ms
    /// and grows on. At 1, an undamped beam with the DEM first ended its run at 0.96
    /// (docs/stability.md has the suite).
    pub energy_tolerance: f64,
    /// Largest energy created (more energy than anything gave the system), as a fraction of
    /// the energy scale: 0.25. Stricter than the interface error's, which may be energy lost:
    /// the default scene creates 0.004 and the forced vibration none, while the two staggered
    /// runs of the suite that created 0.44 and 0.49 were the ones whose error falls steeply
    /// with the step (to 0.002 and 0.05 at a fifth of it), one of them 30 % off the converged
    /// midspan history (docs/stability.md).
    pub created_tolerance: f64,
    /// Coupling steps at the start (of the run or of a restart) in which the energy checks only
    /// watch: a layer placed on the beam hands over its weight in the first few steps while the
    /// mean force it carries, and so the scale, is still building up (measured against the
    /// energy given alone: 1.3 and 1.5 at steps 2 and 3 of the default scene, more than 5 in
    /// scenes that end stable). A non-finite value or an overlap is stopped at once.
    pub grace_steps: u64,
    /// Largest disk overlap as a fraction of the smaller radius. Soft-contact DEM is accurate
    /// for overlaps of about 1 %; at 20 % the contact law no longer describes the grains.
    pub max_overlap_ratio: f64,
}

impl Default for GuardConfig {
    fn default() -> Self {
        GuardConfig {
            enabled: true,
            energy_tolerance: 0.5,
            created_tolerance: 0.25,
            grace_steps: 10,
            max_overlap_ratio: 0.2,
        }
    }
}

impl GuardConfig {
    /// Refuse thresholds that are not positive and finite, naming the field.
    pub fn validate(&self) -> Result<(), interface::FieldError> {
        for (key, v) in [
            ("guard.energy_tolerance", self.energy_tolerance),
            ("guard.created_tolerance", self.created_tolerance),
            ("guard.max_overlap_ratio", self.max_overlap_ratio),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(interface::FieldError::new(
                    key,
                    format!("must be positive and finite, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// What the guard knows of the run, for its diagnoses.
#[derive(Debug, Clone)]
pub struct Context {
    /// The coupling scheme.
    pub scheme: CouplingScheme,
    /// The coupling step, s.
    pub dt: f64,
    /// DEM substeps per coupling step, when the granular solver says.
    pub dem_substeps: Option<usize>,
    /// The beam's mass, kg, when the scene's beam is one the coordinator can read.
    pub beam_mass: Option<f64>,
    /// The beam's first bending frequency, Hz, likewise.
    pub beam_frequency_hz: Option<f64>,
    /// Gravitational acceleration (magnitude), m/s^2, if the scene has gravity.
    pub gravity: Option<f64>,
    /// The granular layer's thickness, m, when the scene describes its packing in rows (the
    /// built-in DEM's `[dem.packing]`): half of it times the weight the beam carries is the layer's
    /// potential-energy scale.
    pub layer_height: Option<f64>,
    /// Whether the built-in beam integrates without numerical dissipation (Newmark, or
    /// generalized-alpha with rho_inf = 1); `None` for another beam.
    pub beam_undamped: Option<bool>,
    /// The gain of the layer's bottom contacts over one coupling step, `(kc / d) dt^2 / mu`
    /// (contact stiffness per length of beam, the beam's mass per length): the growth of the
    /// staggered exchange's force delay goes with it (docs/stability.md). `None` when either
    /// side cannot say (Hertz contacts, another solver).
    pub contact_gain: Option<f64>,
}

/// The first violation: when, which check, by how much, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Simulated time at the end of the step that violated, s.
    pub t: f64,
    /// The step (1-based: steps done).
    pub step: u64,
    /// The check: "non-finite", "interface-energy", "energy-created", "overlap" or
    /// "implicit-unconverged".
    pub metric: &'static str,
    /// Its value (a ratio to the scale or to the radius; NaN for non-finite).
    pub value: f64,
    /// Its limit.
    pub limit: f64,
    /// The diagnosis: mechanism, numbers, what to change.
    pub diagnosis: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the run became unphysical at t = {:.6e} s (coupling step {}): {}",
            self.t, self.step, self.diagnosis
        )
    }
}

/// Positions of the observables the guard reads, in the beam's and the layer's lists.
#[derive(Debug, Clone, Default)]
struct Columns {
    beam_kinetic: Option<usize>,
    beam_elastic: Option<usize>,
    beam_interface: Option<usize>,
    beam_external: Option<usize>,
    beam_damping: Option<usize>,
    beam_w_mid: Option<usize>,
    dem_kinetic: Option<usize>,
    dem_stored: Option<usize>,
    dem_dissipated: Option<usize>,
    dem_gravity: Option<usize>,
    dem_boundary: Option<usize>,
    dem_overlap: Option<usize>,
}

/// The largest values seen, for the summary.
#[derive(Debug, Clone, Copy, Default)]
struct Worst {
    interface_energy: f64,
    energy_created: f64,
    overlap: f64,
    energy_scale: f64,
}

/// The guard of one run.
#[derive(Debug, Clone)]
pub struct Guard {
    config: GuardConfig,
    context: Context,
    columns: Columns,
    beam_names: Vec<String>,
    dem_names: Vec<String>,
    initial_energy: Option<f64>,
    first_energy: Option<f64>,
    max_deflection: f64,
    checked: u64,
    scale: f64,
    worst: Worst,
    violation: Option<Violation>,
}

impl Guard {
    /// A guard for participants declaring `beam` and `dem` observables.
    pub fn new(config: GuardConfig, context: Context, beam: &[String], dem: &[String]) -> Self {
        let at = |names: &[String], key: &str| names.iter().position(|n| n == key);
        let columns = Columns {
            beam_kinetic: at(beam, "kinetic_energy"),
            beam_elastic: at(beam, "elastic_energy"),
            beam_interface: at(beam, "interface_work"),
            beam_external: at(beam, "external_work"),
            beam_damping: at(beam, "damping_dissipation"),
            beam_w_mid: at(beam, "w_mid"),
            dem_kinetic: at(dem, "kinetic_energy"),
            dem_stored: at(dem, "stored_energy"),
            dem_dissipated: at(dem, "dissipated_energy"),
            dem_gravity: at(dem, "gravity_work"),
            dem_boundary: at(dem, "boundary_work"),
            dem_overlap: at(dem, "max_overlap_ratio"),
        };
        Guard {
            config,
            context,
            columns,
            beam_names: beam.to_vec(),
            dem_names: dem.to_vec(),
            initial_energy: None,
            first_energy: None,
            max_deflection: 0.0,
            checked: 0,
            scale: 0.0,
            worst: Worst::default(),
            violation: None,
        }
    }

    /// The checks this guard can run with the observables it was given.
    pub fn active_checks(&self) -> Vec<&'static str> {
        let c = &self.columns;
        let mut v = vec!["non-finite"];
        if c.beam_interface.is_some() && c.dem_boundary.is_some() {
            v.push("interface-energy");
        }
        if self.energy_terms_known() {
            v.push("energy-created");
        }
        if c.dem_overlap.is_some() {
            v.push("overlap");
        }
        v
    }

    fn energy_terms_known(&self) -> bool {
        let c = &self.columns;
        [
            c.beam_kinetic,
            c.beam_elastic,
            c.beam_external,
            c.beam_damping,
            c.dem_kinetic,
            c.dem_stored,
            c.dem_dissipated,
            c.dem_gravity,
        ]
        .iter()
        .all(Option::is_some)
    }

    /// Check the state after step `step` (steps done) at time `t`; the first violation is
    /// returned (and kept for the summary). A disabled guard only records the worst values.
    pub fn check(
        &mut self,
        step: u64,
        t: f64,
        beam: &[f64],
        dem: &[f64],
        interface: &InterfaceState,
    ) -> Result<(), Violation> {
        if self.violation.is_some() {
            return Ok(());
        }
        let found = self.evaluate(step, t, beam, dem, interface);
        match found {
            Some(v) if self.config.enabled => {
                self.violation = Some(v.clone());
                Err(v)
            }
            _ => Ok(()),
        }
    }

    /// Check that implicit step `step` converged: a step left above ten times
    /// `coupling.tolerance` after `coupling.max_iterations` is a violation (the force the beam
    /// stepped with is not the granular side's), kept for the summary like the others.
    pub fn check_iterations(
        &mut self,
        step: u64,
        t: f64,
        config: &ImplicitConfig,
        it: StepIterations,
    ) -> Result<(), Violation> {
        let limit = 10.0 * config.tolerance;
        if self.violation.is_some() || !self.config.enabled || it.residual <= limit {
            return Ok(());
        }
        let gain = match (it.gain, it.hopeless) {
            (Some(g), Some(n)) => format!(
                " A relaxed guess diverged: the interface map's gain is at least {g:.3e}, and \
                 constant relaxation would have needed about {n:.0} more iterations, more than \
                 were left."
            ),
            (Some(g), None) => {
                format!(" A relaxed guess diverged: the interface map's gain is at least {g:.3e}.")
            }
            _ => String::new(),
        };
        let diagnosis = format!(
            "the implicit iteration did not converge: after {} iterations (of \
             coupling.max_iterations = {}) the interface force residual is {:.3e} of the force, \
             more than ten times coupling.tolerance = {:e}.{gain} The interface map's gain grows \
             with the contact stiffness times the step squared over the beam's mass per \
             sample (docs/stability.md). Change: coupling.adaptive = true (retry the step at \
             shorter windows; each halving divides the gain by four), a shorter coupling.dt \
             (now {:.3e} s), coupling.acceleration = \"iqn-ils\" (now \"{}\"), more \
             coupling.max_iterations, or a smaller coupling.relaxation (now {})",
            it.iterations,
            config.max_iterations,
            it.residual,
            config.tolerance,
            self.context.dt,
            config.acceleration.name(),
            config.relaxation,
        );
        let v = Violation {
            t,
            step,
            metric: "implicit-unconverged",
            value: it.residual,
            limit,
            diagnosis,
        };
        self.violation = Some(v.clone());
        Err(v)
    }

    fn evaluate(
        &mut self,
        step: u64,
        t: f64,
        beam: &[f64],
        dem: &[f64],
        interface: &InterfaceState,
    ) -> Option<Violation> {
        let violation = |metric, value, limit, diagnosis| Violation {
            t,
            step,
            metric,
            value,
            limit,
            diagnosis,
        };
        if let Some(what) = non_finite(&self.beam_names, beam, &self.dem_names, dem, interface) {
            let diagnosis = format!(
                "{what} is not finite: the coupled solution diverged. {}",
                self.mechanism(interface, t)
            );
            return Some(violation("non-finite", f64::NAN, 0.0, diagnosis));
        }
        let c = self.columns.clone();
        let get = |v: &[f64], i: Option<usize>| i.map(|i| v[i]);
        let sum = |terms: &[Option<f64>]| terms.iter().try_fold(0.0, |a, x| x.map(|x| a + x));
        // The energy scale: what the system was given, its initial energy and the work of
        // gravity and of the loads. Not its present energy, which an instability inflates.
        let beam_energy = sum(&[get(beam, c.beam_kinetic), get(beam, c.beam_elastic)]);
        let dem_energy = sum(&[get(dem, c.dem_kinetic), get(dem, c.dem_stored)]);
        let first = *self
            .first_energy
            .get_or_insert(beam_energy.unwrap_or(0.0) + dem_energy.unwrap_or(0.0));
        // The work of the weight the beam carries over its largest midspan deflection: what a
        // layer resting on the beam hands it, when the drop onto the beam gave almost nothing
        // (it grows only with the amplitude, an interface error of an instability with its
        // square).
        if let Some(w) = get(beam, c.beam_w_mid) {
            self.max_deflection = self.max_deflection.max(w.abs());
        }
        let carried = (t > 0.0).then(|| interface.impulse_to_beam[1].abs() / t);
        let weight_work = carried.map(|f| f * self.max_deflection);
        // The layer's potential-energy scale: its weight on the beam times half its height.
        let potential = carried
            .zip(self.context.layer_height)
            .map(|(f, h)| 0.5 * f * h);
        for e in [
            Some(first),
            get(dem, c.dem_gravity).map(f64::abs),
            get(beam, c.beam_external).map(f64::abs),
            weight_work,
            potential,
        ]
        .into_iter()
        .flatten()
        {
            self.scale = self.scale.max(e);
        }
        self.worst.energy_scale = self.scale;
        let scale = self.scale;
        let ratio = |x: f64| if scale > 0.0 { x / scale } else { 0.0 };
        self.checked += 1;
        // In the grace steps nothing exceeds an infinite limit, and nothing is recorded.
        let graced = self.checked <= self.config.grace_steps;
        let limit_of = |tolerance: f64| if graced { f64::INFINITY } else { tolerance };
        let limit = limit_of(self.config.energy_tolerance);
        if let (Some(wb), Some(wd)) = (get(beam, c.beam_interface), get(dem, c.dem_boundary)) {
            let error = wb + wd;
            let r = ratio(error.abs());
            if !graced {
                self.worst.interface_energy = self.worst.interface_energy.max(r);
            }
            if r > limit {
                let diagnosis = format!(
                    "the interface energy error (the boundary's work on the layer plus the \
                     layer's work on the beam) is {error:.3e} J, {r:.2} times the system's energy \
                     scale {:.3e} J (guard.energy_tolerance = {limit}). {}",
                    self.scale,
                    self.mechanism(interface, t)
                );
                return Some(violation("interface-energy", r, limit, diagnosis));
            }
        }
        if self.energy_terms_known() {
            let total = beam_energy.unwrap_or(0.0) + dem_energy.unwrap_or(0.0);
            let supplied = get(dem, c.dem_gravity).unwrap_or(0.0)
                + get(beam, c.beam_external).unwrap_or(0.0)
                - get(dem, c.dem_dissipated).unwrap_or(0.0)
                - get(beam, c.beam_damping).unwrap_or(0.0);
            let initial = *self.initial_energy.get_or_insert(total - supplied);
            let created = total - supplied - initial;
            let r = ratio(created);
            if !graced {
                self.worst.energy_created = self.worst.energy_created.max(r);
            }
            let limit = limit_of(self.config.created_tolerance);
            if r > limit {
                let diagnosis = format!(
                    "the system holds {created:.3e} J more energy than gravity, the loads and the \
                     initial state gave it, net of dissipation: {r:.2} times its energy scale \
                     {:.3e} J (guard.created_tolerance = {limit}). {}",
                    self.scale,
                    self.mechanism(interface, t)
                );
                return Some(violation("energy-created", r, limit, diagnosis));
            }
        }
        if let Some(o) = get(dem, c.dem_overlap) {
            self.worst.overlap = self.worst.overlap.max(o);
            let limit = self.config.max_overlap_ratio;
            if o > limit {
                let step = match self.context.dem_substeps {
                    Some(n) => format!(
                        "the DEM step {:.3e} s too long for the impacts; raise \
                         dem.contact.normal_stiffness, or dem.substeps (now {n})",
                        self.context.dt / n as f64
                    ),
                    None => "the granular solver's step too long for the impacts; stiffen its \
                             contacts or shorten its step"
                        .to_string(),
                };
                let diagnosis = format!(
                    "a disk overlap reached {:.1} % of the smaller radius (guard.max_overlap_ratio \
                     = {limit}): the contacts are too soft for the load, or {step}",
                    100.0 * o,
                );
                return Some(violation("overlap", o, limit, diagnosis));
            }
        }
        None
    }

    /// The likely mechanism of an energy violation, with its numbers and what to change.
    fn mechanism(&self, interface: &InterfaceState, t: f64) -> String {
        let cx = &self.context;
        // The mass the beam carries, from the mean vertical impulse it received.
        let carried = match (cx.gravity, t > 0.0) {
            (Some(g), true) if g > 0.0 => Some(-interface.impulse_to_beam[1] / (g * t)),
            _ => None,
        };
        let ratio = carried.zip(cx.beam_mass).map(|(m, b)| m / b);
        let staggered = cx.scheme.name();
        let mut s = match ratio {
            Some(r) if r >= 1.0 && cx.scheme == CouplingScheme::Implicit => format!(
                "The beam carries about {:.3e} kg of layer, {r:.1} times its own mass; the \
                 implicit scheme has no added-mass instability once each step converges, so \
                 look at coupling.tolerance (a loose tolerance leaves an energy error of its \
                 order every step) and at the steps per period below",
                carried.unwrap_or(0.0)
            ),
            Some(r) if r >= 1.0 => format!(
                "Likely mechanism: the added-mass instability of staggered coupling. The beam \
                 carries about {:.3e} kg of layer, {r:.1} times its own mass, and every \
                 sequentially staggered scheme ({staggered} here) becomes unstable above a mass \
                 ratio of order one{}. Change: coupling.scheme = \"implicit\", which iterates \
                 each step to convergence and removes it, or coupling.scheme = \
                 \"serial-beam-first\" with beam.scheme = \"generalized-alpha\" and \
                 beam.rho_inf = 0 (more robust, not unconditionally stable), or a lighter layer \
                 or a heavier or stiffer beam",
                carried.unwrap_or(0.0),
                self.step_dependence()
            ),
            _ => String::from(
                "Likely mechanism: a staggered exchange that creates energy at the interface",
            ),
        };
        if let Some(f) = cx.beam_frequency_hz {
            let per_period = 1.0 / (f * cx.dt);
            if per_period < 20.0 {
                s.push_str(&format!(
                    ". The coupling step {:.3e} s resolves the beam's first mode ({f:.1} Hz) with \
                     only {per_period:.1} steps per period: shorten coupling.dt",
                    cx.dt
                ));
            }
        }
        if cx.beam_undamped == Some(true) {
            s.push_str(
                ". The beam's integrator has no numerical dissipation (beam.scheme = \"newmark\", \
                 or generalized-alpha with beam.rho_inf = 1): energy the contacts pump into its \
                 unresolved element modes stays there; use generalized-alpha with \
                 beam.rho_inf = 0",
            );
        }
        if ratio.is_none_or(|r| r < 1.0) {
            s.push_str(&format!(
                " (layer/beam mass ratio {}); try a shorter coupling.dt (now {:.3e} s) or \
                 more dem.substeps",
                ratio.map_or("unknown".to_string(), |r| format!("{r:.2}")),
                cx.dt
            ));
        }
        s
    }

    /// What a shorter coupling step does to a staggered exchange that creates energy: nothing in
    /// the rigid-contact limit; with contacts of known stiffness the force delay is a negative
    /// damping `kc dt`, whose growth goes with the gain `kc dt^2 / mu`, so the step for a gain of
    /// one is the numbers a user can act on.
    fn step_dependence(&self) -> String {
        let cx = &self.context;
        match cx.contact_gain {
            Some(g) if g.is_finite() && g > 0.0 => format!(
                "; the layer's bottom contacts have a gain kc dt^2 / mu = {g:.3} over the coupling \
                 step, and the delayed force's growth per step goes with it: a shorter \
                 coupling.dt lowers it as dt^2 (coupling.dt = {:.3e} s for a gain of one, now \
                 {:.3e} s), a cure where the gain is what drives it (docs/stability.md)",
                cx.dt / g.sqrt(),
                cx.dt
            ),
            _ => "; in the rigid-contact picture a shorter coupling step does not cure it".into(),
        }
    }

    /// A warning for a run that stayed within the limits but came within a factor of two of
    /// one: its figures deserve a look at the energy columns.
    pub fn warning(&self) -> Option<String> {
        if self.violation.is_some() {
            return None;
        }
        let w = &self.worst;
        let (interface, created) = (self.config.energy_tolerance, self.config.created_tolerance);
        (w.interface_energy > 0.5 * interface || w.energy_created > 0.5 * created).then(|| {
            format!(
                "the run stayed within the stability guard's limits but came close: interface \
                 energy error {:.2} (guard.energy_tolerance = {interface}) and energy created \
                 {:.2} (guard.created_tolerance = {created}) of the energy scale {:.3e} J; \
                 check the energy columns of timeseries.csv before trusting its figures",
                w.interface_energy, w.energy_created, w.energy_scale
            )
        })
    }

    /// `stability` for `summary.json`.
    pub fn summary(&self) -> Value {
        json!({
            "verdict": if self.violation.is_some() { "unstable" } else { "stable" },
            "warning": self.warning(),
            "guard": if self.config.enabled { "on" } else { "off" },
            "checks": self.active_checks(),
            "first_violation": self.violation.as_ref().map(|v| json!({
                "t_s": v.t,
                "step": v.step,
                "metric": v.metric,
                "value": if v.value.is_finite() { json!(v.value) } else { json!(null) },
                "limit": v.limit,
                "diagnosis": v.diagnosis,
            })),
            "worst": {
                "interface_energy_error_over_scale": self.worst.interface_energy,
                "energy_created_over_scale": self.worst.energy_created,
                "max_overlap_ratio": self.worst.overlap,
                "energy_scale_j": self.worst.energy_scale,
            },
            "thresholds": {
                "energy_tolerance": self.config.energy_tolerance,
                "created_tolerance": self.config.created_tolerance,
                "grace_steps": self.config.grace_steps,
                "max_overlap_ratio": self.config.max_overlap_ratio,
            },
        })
    }
}

/// The first non-finite value, named.
fn non_finite(
    beam_names: &[String],
    beam: &[f64],
    dem_names: &[String],
    dem: &[f64],
    s: &InterfaceState,
) -> Option<String> {
    let name = |names: &[String], i: usize| names.get(i).cloned().unwrap_or_else(|| i.to_string());
    if let Some(i) = beam.iter().position(|x| !x.is_finite()) {
        return Some(format!("the beam's observable `{}`", name(beam_names, i)));
    }
    if let Some(i) = dem.iter().position(|x| !x.is_finite()) {
        return Some(format!(
            "the granular side's observable `{}`",
            name(dem_names, i)
        ));
    }
    let bad = |v: &[[f64; 2]]| {
        v.iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    };
    if let Some(i) = bad(&s.position) {
        return Some(format!("the beam surface position at vertex {i}"));
    }
    if let Some(i) = bad(&s.velocity) {
        return Some(format!("the beam surface velocity at vertex {i}"));
    }
    if let Some(i) = bad(&s.force) {
        return Some(format!("the interface force at vertex {i}"));
    }
    None
}

#[cfg(test)]
mod tests;
