//! The DEM side of the coupling: [`DemParticipant`] implements [`interface::Participant`].
//!
//! The beam is seen as the deformable boundary: each window the coordinator hands over the
//! interface vertices' positions at the window's start and end; the participant takes
//! `substeps` DEM steps with the boundary moving linearly between them and hands back the
//! window-averaged force the disks exerted on each vertex (impulse / window length, so the
//! momentum the beam receives is exactly what the disks lost).

use crate::config::SceneConfig;
use crate::simulation::Simulation;
use interface::scene::FieldError;
use interface::snapshot;
use interface::{Declaration, Field, FieldSet, Participant, ParticipantError, StepOutcome};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Names of the scalar observables before the per-wall ones, in order.
pub const OBSERVABLES: [&str; 5] = [
    "kinetic_energy",
    "stored_energy",
    "dissipated_energy",
    "gravity_work",
    "boundary_work",
];

/// The DEM solver as a coupling participant.
pub struct DemParticipant {
    sim: Simulation,
    substeps: usize,
    out_dir: Option<PathBuf>,
    vertices: Option<usize>,
    window: Window,
    completed_contacts: u64,
    last_substep: f64,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Window {
    start: Option<Vec<[f64; 2]>>,
    end: Option<Vec<[f64; 2]>>,
}

fn perr(e: impl std::fmt::Display) -> ParticipantError {
    ParticipantError::new(e.to_string())
}

impl DemParticipant {
    /// Build from the DEM keys of a scene (packing files relative to the working directory);
    /// each coupling step is split into `substeps` DEM steps; frames and `dem.json` go to
    /// `out_dir` if given.
    pub fn new(
        scene: &SceneConfig,
        substeps: usize,
        out_dir: Option<PathBuf>,
    ) -> Result<Self, FieldError> {
        if substeps == 0 {
            return Err(FieldError::new("dem.substeps", "must be at least 1"));
        }
        let (sim, _) = scene.build(Path::new("."))?;
        Ok(Self {
            sim,
            substeps,
            out_dir,
            vertices: None,
            window: Window::default(),
            completed_contacts: 0,
            last_substep: 0.0,
        })
    }

    /// The simulation (read only).
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// Total mass of the disks, kg.
    pub fn total_mass(&self) -> f64 {
        self.sim.disks.total_mass()
    }

    /// Contact duration of the lightest pair (the stiffest contact for Hertz at the scene's
    /// impact-speed bound), s.
    pub fn contact_duration(&self) -> f64 {
        self.sim.step_limits().contact_duration
    }

    /// Critical step of Verlet for the stiffest contact of the lightest pair, `2 / omega_max`, s.
    pub fn critical_step(&self) -> f64 {
        self.sim.step_limits().critical_step
    }

    /// The largest DEM substep accepted (`SAFETY x critical_step`), s.
    pub fn max_substep(&self) -> f64 {
        self.sim.step_limits().max_step
    }

    fn observable_names(&self) -> Vec<String> {
        let mut v: Vec<String> = OBSERVABLES.iter().map(|s| s.to_string()).collect();
        for k in 0..self.sim.wall_forces().len() {
            v.push(format!("wall{k}_fx"));
            v.push(format!("wall{k}_fy"));
        }
        v.push("contacts".into());
        v.push("max_overlap_ratio".into());
        v
    }

    fn figures(&self) -> serde_json::Value {
        let lim = self.sim.step_limits();
        let e = self.sim.energy();
        let walls: Vec<_> = self
            .sim
            .wall_forces_averaged()
            .iter()
            .map(|f| serde_json::json!({"fx": f[0], "fy": f[1]}))
            .collect();
        serde_json::json!({
            "particles": self.sim.disks.len(),
            "total_mass": self.total_mass(),
            "contact_duration": lim.contact_duration,
            "critical_step": lim.critical_step,
            "max_substep": lim.max_step,
            "substep": self.last_substep,
            "time": self.sim.time,
            "steps": self.sim.steps,
            "rebuilds": self.sim.broad.rebuilds,
            "threads": self.sim.threads(),
            "threads_used": self.sim.threads_used(),
            "contacts": self.sim.contact_count(),
            "contacts_completed": self.completed_contacts,
            "energy": e,
            "walls": walls,
        })
    }
}

impl Participant for DemParticipant {
    fn source_id(&self) -> u64 {
        crate::SOURCE_ID
    }

    fn name(&self) -> &str {
        "dem"
    }

    fn declare(&self) -> Declaration {
        Declaration {
            vertices: None,
            provides: FieldSet::of(&[Field::Force]),
            needs: FieldSet::of(&[Field::WindowStart, Field::WindowEnd]),
            observables: self.observable_names(),
        }
    }

    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError> {
        if vertices < 2 {
            return Err(perr(format!(
                "the deformable boundary needs at least 2 vertices, the partner offers {vertices}"
            )));
        }
        self.vertices = Some(vertices);
        Ok(())
    }

    fn read(&mut self, field: Field, data: &[[f64; 2]]) -> Result<(), ParticipantError> {
        let n = self
            .vertices
            .ok_or_else(|| perr("read before initialize"))?;
        if data.len() != n {
            return Err(perr(format!(
                "{field}: {} vertices, expected {n}",
                data.len()
            )));
        }
        if data.iter().flatten().any(|v| !v.is_finite()) {
            return Err(perr(format!("{field}: non-finite vertex position")));
        }
        match field {
            Field::WindowStart => self.window.start = Some(data.to_vec()),
            Field::WindowEnd => self.window.end = Some(data.to_vec()),
            other => return Err(perr(format!("the DEM participant does not read {other}"))),
        }
        Ok(())
    }

    fn do_step(&mut self, _t: f64, dt: f64) -> Result<StepOutcome, ParticipantError> {
        let (Some(start), Some(end)) = (&self.window.start, &self.window.end) else {
            return Err(perr(
                "do_step before the window's start and end positions were read",
            ));
        };
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(perr(format!(
                "step must be positive and finite, got {dt} s"
            )));
        }
        let sub = dt / self.substeps as f64;
        let lim = self.sim.step_limits();
        if sub > lim.max_step {
            return Ok(StepOutcome::Discard(format!(
                "DEM substep {sub:e} s (= {dt:e} s / {} substeps) is above the stability limit \
                 {:e} s ({} x critical step {:e} s); use at least {} substeps or a shorter step",
                self.substeps,
                lim.max_step,
                crate::integrator::SAFETY,
                lim.critical_step,
                (dt / lim.max_step).ceil()
            )));
        }
        self.sim.set_boundary_window(start, end, dt).map_err(perr)?;
        self.sim.advance(self.substeps, sub);
        self.last_substep = sub;
        self.completed_contacts += self.sim.completed.len() as u64;
        self.sim.completed.clear();
        if !self.sim.disks.is_finite() {
            return Err(perr(format!(
                "the DEM state became non-finite at t = {:e} s; use more substeps",
                self.sim.time
            )));
        }
        Ok(StepOutcome::Ok)
    }

    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError> {
        if field != Field::Force {
            return Err(perr(format!(
                "the DEM participant does not provide {field}"
            )));
        }
        let f = self.sim.vertex_forces_averaged();
        if f.is_empty() {
            out.iter_mut().for_each(|v| *v = [0.0; 2]);
            return Ok(());
        }
        if f.len() != out.len() {
            return Err(perr(format!(
                "force: {} vertices asked, {} known",
                out.len(),
                f.len()
            )));
        }
        out.copy_from_slice(&f);
        Ok(())
    }

    fn observe(&self, out: &mut [f64]) {
        let e = self.sim.energy();
        let mut v = vec![
            e.kinetic,
            e.stored,
            e.dissipated,
            e.gravity_work,
            e.boundary_work,
        ];
        for f in self.sim.wall_forces_averaged() {
            v.push(f[0]);
            v.push(f[1]);
        }
        v.push(self.sim.contact_count() as f64);
        v.push(self.sim.max_overlap_ratio());
        for (o, x) in out.iter_mut().zip(v) {
            *o = x;
        }
    }

    fn save_state(&self) -> Vec<u8> {
        snapshot::encode(&(
            &self.sim,
            &self.window,
            self.completed_contacts,
            self.last_substep,
        ))
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError> {
        let (sim, window, completed, sub): (Simulation, Window, u64, f64) =
            snapshot::decode(bytes).map_err(perr)?;
        if sim.disks.len() != self.sim.disks.len() {
            return Err(perr(format!(
                "the snapshot has {} disks, this scene {}",
                sim.disks.len(),
                self.sim.disks.len()
            )));
        }
        // The threads are how this process computes, not state: keep them.
        let (threads, grain) = (self.sim.threads(), self.sim.grain());
        self.sim = sim;
        self.sim.set_threads(threads).map_err(perr)?;
        self.sim.set_grain(grain);
        self.window = window;
        self.completed_contacts = completed;
        self.last_substep = sub;
        Ok(())
    }

    fn write_frame(&mut self, index: u64) -> Result<(), ParticipantError> {
        let Some(dir) = &self.out_dir else {
            return Ok(());
        };
        let frames = dir.join("frames");
        std::fs::create_dir_all(&frames).map_err(|e| perr(format!("{}: {e}", frames.display())))?;
        let p = frames.join(format!("dem_particles_{index:06}.vtp"));
        crate::output::write_particles_vtp(&self.sim, &p)
            .map_err(|e| perr(format!("{}: {e}", p.display())))?;
        let c = frames.join(format!("dem_contacts_{index:06}.vtp"));
        crate::output::write_contacts_vtp(&self.sim, &c)
            .map_err(|e| perr(format!("{}: {e}", c.display())))?;
        crate::frames_csv::write(&self.sim, &frames, index)
            .map_err(|e| perr(format!("{}: {e}", frames.display())))?;
        Ok(())
    }

    fn terminate(&mut self) -> Result<(), ParticipantError> {
        let Some(dir) = &self.out_dir else {
            return Ok(());
        };
        std::fs::create_dir_all(dir).map_err(|e| perr(format!("{}: {e}", dir.display())))?;
        let p = dir.join("dem.json");
        let text = serde_json::to_string_pretty(&self.figures()).map_err(perr)?;
        std::fs::write(&p, text).map_err(|e| perr(format!("{}: {e}", p.display())))
    }
}
