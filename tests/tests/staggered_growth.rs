//! How fast the staggered schemes grow an oscillation, measured on the solver dummies and held
//! against the linear analysis of docs/stability.md ("Why staggered schemes grow").
//!
//! The dummies are held linear: the layer is glued to the plate (`dummy.bonded`), gravity is
//! off, and both start in the coupled system's contact mode. Handing the plate the contact force
//! of the step before (serial beam first, parallel) delays that force by one coupling step `dt`:
//! `f(t - dt) = f(t) - dt f'(t)`, a negative damping `kc dt` on the contact's relative motion.
//! Averaged over a cycle of the contact mode (plate amplitude 1, layer amplitude `u`), it grows
//! the mode's amplitude by
//!
//! `rho - 1 = kc dt^2 (1 - u) / (2 (M + m u^2))` per step,
//!
//! which is `kc dt^2 / (2 M)` whatever the layer's mass when the contact is much stiffer than the
//! plate's support (`u = -M / m`): the contact stiffness over the step decides, not the mass
//! ratio. The DEM-first scheme hands over the force of the same window and has no such term.

use coordinator::post::study::coupling_delay_windows;
use coordinator::{CouplingScheme, Mode};
use gleb_tests::{Series, run_scene, slope, temp_dir};

/// Coupling step of every run, s.
const DT: f64 = 1e-4;
/// Plate mass and support stiffness (the dummy scene's).
const PLATE_MASS: f64 = 1.0;
const SUPPORT: f64 = 4.0e4;
/// The start's plate displacement, m (the system is linear: any size does).
const START: f64 = 1e-6;

/// A linear two-mass system and how its plate and contact are modelled.
#[derive(Debug, Clone, Copy)]
struct System {
    /// Layer mass, kg.
    m: f64,
    /// Contact stiffness, N/m.
    kc: f64,
    /// Contact dashpot's damping ratio.
    zeta: f64,
    /// The plate's generalized-alpha `rho_inf`; `None` for the trapezoidal rule.
    rho_inf: Option<f64>,
    /// Start in the lower (global) mode, the layer riding on the plate, instead of the contact
    /// mode.
    global: bool,
}

impl System {
    fn elastic(m: f64, kc: f64) -> System {
        System {
            m,
            kc,
            zeta: 0.0,
            rho_inf: None,
            global: false,
        }
    }

    /// The contact stiffness over the step, `kc dt^2 / M`: the gain of the force delay.
    fn gain(&self) -> f64 {
        self.kc * DT * DT / PLATE_MASS
    }

    /// The squared frequency and the layer/plate amplitude ratio of the mode the run starts in,
    /// a root of `(K + kc - M w^2)(kc - m w^2) = kc^2`: the upper (contact) one, or the lower
    /// (global) one when `global`.
    fn mode(&self) -> (f64, f64) {
        let (big_m, k, m, kc) = (PLATE_MASS, SUPPORT, self.m, self.kc);
        let (a, b, c) = (big_m * m, -(big_m * kc + m * (k + kc)), k * kc);
        let root = if self.global { -1.0 } else { 1.0 } * (b * b - 4.0 * a * c).sqrt();
        let w2 = (-b + root) / (2.0 * a);
        (w2, (k + kc - big_m * w2) / kc)
    }

    fn contact_mode(&self) -> f64 {
        self.mode().1
    }

    /// The first-order growth per step of the force delay (module docs).
    fn delay_growth(&self) -> f64 {
        let u = self.contact_mode();
        self.kc * DT * DT * (1.0 - u) / (2.0 * (PLATE_MASS + self.m * u * u))
    }

    /// The contact dashpot's growth per step of the mode the run starts in (negative: it damps):
    /// `-c (1 - u)^2 dt / (2 (M + m u^2))` with the dummies' dashpot `c = 2 zeta sqrt(kc m)`.
    fn dashpot_growth(&self) -> f64 {
        let u = self.mode().1;
        let c = 2.0 * self.zeta * (self.kc * self.m).sqrt();
        -c * (1.0 - u).powi(2) * DT / (2.0 * (PLATE_MASS + self.m * u * u))
    }

    fn sets(&self, scheme: &str, steps: usize, guard: bool) -> Vec<String> {
        let mut sets = vec![
            format!("duration={:?}", steps as f64 * DT),
            format!("coupling.dt={DT:?}"),
            format!("output.interval={DT:?}"),
            format!("coupling.scheme={scheme:?}"),
            format!("guard.enabled={guard}"),
            "dummy.bonded=true".into(),
            "dummy.gravity=0.0".into(),
            format!("dummy.plate_mass={PLATE_MASS:?}"),
            format!("dummy.plate_stiffness={SUPPORT:?}"),
            format!("dummy.layer_mass={:?}", self.m),
            format!("dummy.contact_stiffness={:?}", self.kc),
            format!("dummy.contact_damping_ratio={:?}", self.zeta),
            format!("dummy.plate_height={START:?}"),
            format!("dummy.height={:?}", START * self.contact_mode()),
        ];
        if let Some(rho) = self.rho_inf {
            sets.push(format!("dummy.rho_inf={rho:?}"));
        }
        sets
    }

    /// The measured growth per step, `rho - 1`: half the slope of the log of the system's
    /// energy (kinetic and elastic, both sides) over the second half of `steps` steps.
    fn measured_growth(&self, scheme: &str, steps: usize) -> f64 {
        let out = temp_dir(&format!(
            "growth-{scheme}-{}-{}-{}-{:?}-{}",
            self.m, self.kc, self.zeta, self.rho_inf, self.global
        ));
        run_scene(
            "dummy-oscillator",
            Mode::Monolithic,
            &out,
            &self.sets(scheme, steps, false),
            None,
        );
        let series = Series::read(&out);
        let energy: Vec<f64> = (0..series.rows.len())
            .map(|i| {
                [
                    "beam.kinetic_energy",
                    "beam.elastic_energy",
                    "dem.kinetic_energy",
                    "dem.stored_energy",
                ]
                .iter()
                .map(|c| series.col(c)[i])
                .sum()
            })
            .collect();
        let half = energy.len() / 2;
        let points: Vec<(f64, f64)> = energy[half..]
            .iter()
            .enumerate()
            .map(|(i, e)| (i as f64, e.ln()))
            .collect();
        (slope(&points) / 2.0).exp() - 1.0
    }
}

/// Steps for an energy growth of about `e^8` at the predicted rate: long enough for the
/// contact mode to dominate the fit, short enough to stay far from overflow.
fn steps_for(growth: f64) -> usize {
    ((4.0 / growth) as usize).clamp(200, 8000)
}

/// The layer masses and contact stiffnesses swept: a third to four times the plate's mass,
/// gains `kc dt^2 / M` from 1e-3 to 3e-2 (the first-order term dominates).
fn sweep() -> impl Iterator<Item = System> {
    [1e5, 1e6, 3e6]
        .into_iter()
        .flat_map(|kc| [0.3, 1.0, 4.0].map(|m| System::elastic(m, kc)))
}

#[test]
fn the_force_delay_grows_the_contact_mode_as_the_closed_form_says() {
    // Tolerance 7 %: the neglected terms are of relative order kc dt^2 / M (3 % at the largest
    // gain swept) times the mode's frequency over the step; measured: within 5.6 %.
    for scheme in ["serial-beam-first", "parallel"] {
        for system in sweep() {
            let predicted = system.delay_growth();
            let measured = system.measured_growth(scheme, steps_for(predicted));
            let error = (measured / predicted - 1.0).abs();
            assert!(
                error < 0.07,
                "{scheme}, {system:?}: growth per step {measured:.4e}, closed form {predicted:.4e} \
                 ({:.1} % off)",
                100.0 * error
            );
        }
    }
}

/// The same delay damps the global mode, the layer riding on the plate: there `1 - u = -m w^2 /
/// (kc - m w^2)`, and the delay's growth per step is `-m w^2 dt^2 / (2 (M + m))` to first order,
/// a damping ratio `(m / (M + m)) w dt / 2` (the forced-vibration study's
/// `coupling_damping_ratio`, docs/report.md): a resonance peak read through a staggered coupling
/// is damped by it. The contact's dashpot (damping ratio 0.215) holds the contact mode, which the
/// staggered start seeds at the order of `kc dt^2 / M` and the delay would grow; it damps the
/// global mode too, by `c (1 - u)^2 dt / (2 (M + m u^2))` per step (`c = 2 zeta sqrt(kc m)`, the
/// dummies' dashpot), which the prediction adds.
#[test]
fn the_force_delay_damps_the_global_mode_as_the_forced_study_says() {
    // Tolerance 3 %: the neglected terms are of relative order kc dt^2 / M = 1e-2 and
    // (w dt)^2; measured: within 0.7 % (m/M = 0.3, 1, 4), the rigid limit within 2 %.
    for m in [0.3, 1.0, 4.0] {
        let system = System {
            zeta: 0.215,
            global: true,
            ..System::elastic(m, 1e6)
        };
        let w = system.mode().0.sqrt();
        let delay = system.delay_growth();
        let dashpot = system.dashpot_growth();
        let measured = system.measured_growth("serial-beam-first", 2000);
        let error = (measured / (delay + dashpot) - 1.0).abs();
        assert!(
            error < 0.03,
            "m = {m}: growth per step {measured:.4e}, closed form {:.4e} (delay {delay:.4e}, \
             dashpot {dashpot:.4e}; {:.1} % off)",
            delay + dashpot,
            100.0 * error
        );
        // The forced study's damping ratio is the delay's in the rigid-contact limit.
        let zeta = m / (PLATE_MASS + m) * w * DT / 2.0;
        assert!(
            (delay / (-zeta * w * DT) - 1.0).abs() < 0.03,
            "m = {m}: the delay's {delay:.4e} per step against the rigid limit's {:.4e}",
            -zeta * w * DT
        );
    }
}

#[test]
fn dem_first_has_no_first_order_growth_on_a_trapezoidal_plate() {
    // The layer steps over the window the plate will take (extrapolated from its state), and
    // the plate then takes the force of that same window: no delay. What remains is of higher
    // order in the step (measured: at most 0.4 % of the delay's growth over the sweep).
    for system in sweep() {
        let delay = system.delay_growth();
        let measured = system.measured_growth("serial-dem-first", steps_for(delay));
        assert!(
            measured.abs() < 0.02 * delay,
            "{system:?}: DEM-first grows {measured:.3e} per step, the delay's {delay:.3e}"
        );
    }
}

#[test]
fn at_a_gain_past_one_the_contact_dashpot_and_the_beams_damping_decide() {
    // A layer 1.5 times the plate's mass at `kc dt^2 / M = 3`: the contact is unresolved by the
    // coupling step, as a real layer's bottom row on the strip is (docs/stability.md). Elastic
    // contact and no numerical damping: violent growth. The default scene's pair, a restitution
    // of 0.5 (damping ratio 0.215) and generalized-alpha at rho_inf = 0: it decays. Either alone
    // does not suffice.
    let kc = 3.0 * PLATE_MASS / (DT * DT);
    let base = System::elastic(1.5, kc);
    let cases = [
        ("elastic, trapezoidal", base, true),
        (
            "dashpot, trapezoidal",
            System {
                zeta: 0.215,
                ..base
            },
            true,
        ),
        (
            "elastic, rho_inf 0",
            System {
                rho_inf: Some(0.0),
                ..base
            },
            true,
        ),
        (
            "dashpot, rho_inf 0",
            System {
                zeta: 0.215,
                rho_inf: Some(0.0),
                ..base
            },
            false,
        ),
    ];
    assert!((base.gain() - 3.0).abs() < 1e-9);
    for (name, system, grows) in cases {
        let measured = system.measured_growth("serial-beam-first", 200);
        if grows {
            assert!(measured > 0.05, "{name}: growth {measured:.3e} per step");
        } else {
            assert!(measured < 0.0, "{name}: growth {measured:.3e} per step");
        }
    }
}

#[test]
fn the_guard_stops_a_staggered_run_where_the_growth_predicts() {
    // Started at rest with energy E0 in the contact mode, the interface hands the system
    // E0 (rho^(2n) - 1) by step n. The guard's interface-energy check trips when that passes
    // half its energy scale S (E0, or more: the running largest of the mean force the plate
    // carried times its largest deflection), at n = ln(1 + S / (2 E0)) / (2 ln rho).
    for m in [0.3, 1.0, 4.0] {
        for kc in [5e5, 1e6] {
            let system = System::elastic(m, kc);
            let u = system.contact_mode();
            let e0 = 0.5 * SUPPORT * START * START + 0.5 * kc * (START * (1.0 - u)).powi(2);
            let out = temp_dir(&format!("guard-growth-{m}-{kc}"));
            let scene = coordinator::Scene::load(
                "dummy-oscillator",
                &system.sets("serial-beam-first", 2000, true),
            )
            .expect("scene");
            let opts = coordinator::RunOptions {
                mode: Mode::Monolithic,
                out: out.clone(),
                progress: false,
                restart: None,
            };
            assert!(coordinator::run(&scene, &opts).is_err(), "not stopped");
            let summary: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(out.join("summary.json")).expect("summary"),
            )
            .expect("json");
            let stability = &summary["stability"];
            let scale = stability["worst"]["energy_scale_j"]
                .as_f64()
                .expect("scale");
            let predicted =
                (1.0 + scale / (2.0 * e0)).ln() / (2.0 * (1.0 + system.delay_growth()).ln());
            let step = stability["first_violation"]["step"].as_f64().expect("step");
            assert!(
                (step - predicted).abs() <= (0.1 * predicted).max(2.0),
                "m {m}, kc {kc}: stopped at step {step} ({}), predicted {predicted:.1}",
                stability["first_violation"]["metric"]
            );
        }
    }
}

/// The beam's integrator adds its own lag to the exchange's: the force it integrates is the
/// window's average, the force at the window's middle, and generalized-alpha balances it at its
/// `1 - alpha_f` point, `1/2 - alpha_f` of a window later (`fem_solver::TimeScheme::force_lag`;
/// 1/2 at `rho_inf` = 0, the gleb scenes' beam). So the global mode is damped by a delay of that
/// many windows with the implicit scheme and DEM first, and one more with serial beam first and
/// parallel: the study's `coupling_damping_ratio` (`coordinator::post::study`).
#[test]
fn the_beams_force_timing_adds_to_the_exchange_delay_in_every_scheme() {
    // Tolerance 0.05 windows (3 % of the largest delay; the neglected terms as above): measured
    // within 0.041 (m = 4, beam first at rho_inf = 0: 1.459 windows against 1.5).
    let unit = |s: &System| {
        let w2 = s.mode().0;
        -(s.m / (PLATE_MASS + s.m)) * w2 * DT * DT / 2.0
    };
    for rho in [None, Some(0.5), Some(0.0)] {
        let lag = rho.map_or(0.0, |r| {
            fem_solver::TimeScheme::GeneralizedAlpha { rho_inf: r }.force_lag()
        });
        for scheme in [
            CouplingScheme::SerialBeamFirst,
            CouplingScheme::Parallel,
            CouplingScheme::Implicit,
            CouplingScheme::SerialDemFirst,
        ] {
            for m in [0.3, 1.0, 4.0] {
                let system = System {
                    zeta: 0.215,
                    global: true,
                    rho_inf: rho,
                    ..System::elastic(m, 1e6)
                };
                let measured = system.measured_growth(scheme.name(), 2000);
                let windows = (measured - system.dashpot_growth()) / unit(&system);
                let predicted = coupling_delay_windows(scheme, lag);
                assert!(
                    (windows - predicted).abs() < 0.05,
                    "{} at rho_inf {rho:?}, m = {m}: the global mode decays as a delay of \
                     {windows:.3} windows, predicted {predicted}",
                    scheme.name()
                );
            }
        }
    }
}
