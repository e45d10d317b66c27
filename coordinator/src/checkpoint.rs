//! Checkpoints: written so that a failure never costs the last good one, and verified on
//! restart before anything is restored.
//!
//! A checkpoint is a folder `OUT/checkpoint` holding each participant's state (`beam.state`,
//! `dem.state`, in the participant's own format) and `coordinator.state`, a snapshot (tag,
//! format, length, checksum) of the coordinator's part that is also the folder's manifest: the
//! protocol version, what the scene's model was (one hash per top-level table that shapes the
//! state), the solvers' names and vertex count, and the length and checksum of both state
//! files. A restart checks all of it before a participant is started (the files) and before
//! a participant restores (the solvers), so a truncated, corrupted or foreign checkpoint is
//! refused with a reason naming the file and never half restored.

use std::path::{Path, PathBuf};

use interface::snapshot;
use interface::wire::PROTOCOL_VERSION;
use serde::{Deserialize, Serialize};

use crate::Scene;
use crate::scheme::InterfaceState;

/// The files of a checkpoint folder, in the order they are written.
const BEAM_FILE: &str = "beam.state";
const DEM_FILE: &str = "dem.state";
const COORDINATOR_FILE: &str = "coordinator.state";

/// Top-level keys that do not shape the solvers' state: a restart may change them (run longer,
/// write other output, guard otherwise, study otherwise). `[coupling]` counts by its `dt` and
/// `scheme` only (placement, routing and waits are how it runs, not what).
const FREE_KEYS: [&str; 4] = ["duration", "output", "guard", "study"];

/// Length and checksum of a participant's state file, taken when it was written.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct FileSum {
    len: u64,
    checksum: u64,
}

/// The coordinator's part of a checkpoint, and the checkpoint's manifest.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CoordinatorState {
    /// Coupling steps done.
    pub step: u64,
    /// The interface's position, velocity and impulses after them.
    pub interface: InterfaceState,
    /// The next frame index.
    pub frame: u64,
    /// The implicit scheme's accelerator memory (empty for the other schemes), so a restart
    /// continues with the same quasi-Newton columns.
    pub implicit: crate::implicit::Memory,
    protocol: u32,
    /// `(top-level key, hash)` of the scene's model, sorted by key.
    model: Vec<(String, u64)>,
    /// The participants' names (their handshakes) and the interface vertices.
    beam_name: String,
    dem_name: String,
    vertices: u64,
    beam_file: FileSum,
    dem_file: FileSum,
}

/// What identifies the run a checkpoint belongs to: its scene's model and solvers.
#[derive(Debug, Clone)]
pub struct Identity {
    /// `(top-level key, hash)` of the scene's model.
    model: Vec<(String, u64)>,
    /// The beam's and the DEM's handshake names.
    pub beam_name: String,
    /// See `beam_name`.
    pub dem_name: String,
    /// Interface vertices.
    pub vertices: usize,
}

/// One hash per top-level key of `scene` that shapes the solvers' state.
pub fn model_of(scene: &Scene) -> Vec<(String, u64)> {
    let mut out: Vec<(String, u64)> = scene
        .table
        .iter()
        .filter(|(k, _)| !FREE_KEYS.contains(&k.as_str()))
        .map(|(k, v)| {
            let v = match (k.as_str(), v) {
                ("coupling", toml::Value::Table(t)) => toml::Value::Table(
                    t.iter()
                        .filter(|(k, _)| matches!(k.as_str(), "dt" | "scheme"))
                        .map(|(k, v)| (k.clone(), v.clone()))
                        .collect(),
                ),
                _ => v.clone(),
            };
            (k.clone(), snapshot::checksum(v.to_string().as_bytes()))
        })
        .collect();
    out.sort();
    out
}

impl Identity {
    /// The identity of a run of `scene` whose participants introduced themselves as
    /// `beam_name` and `dem_name` and agreed on `vertices`.
    pub fn new(scene: &Scene, beam_name: &str, dem_name: &str, vertices: usize) -> Identity {
        Identity {
            model: model_of(scene),
            beam_name: beam_name.into(),
            dem_name: dem_name.into(),
            vertices,
        }
    }
}

fn sum_of(path: &Path) -> Result<FileSum, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    Ok(FileSum {
        len: bytes.len() as u64,
        checksum: snapshot::checksum(&bytes),
    })
}

/// Write `out/checkpoint` for `step` so that a failure at any point keeps the last good one: the
/// states go into `checkpoint.partial`, which replaces `checkpoint` only once complete (the old
/// one moved aside first and removed last). A failure (a participant's save, a file) removes
/// the partial folder (it may fill the disk) and says which file and that the last good
/// checkpoint is kept.
#[allow(clippy::too_many_arguments)]
pub fn write<B: interface::Link, D: interface::Link>(
    out: &Path,
    identity: &Identity,
    step: u64,
    interface: &InterfaceState,
    frame: u64,
    implicit: &crate::implicit::Memory,
    beam: &mut interface::Client<B>,
    dem: &mut interface::Client<D>,
) -> Result<(), String> {
    let tmp = out.join("checkpoint.partial");
    let dst = out.join("checkpoint");
    let old = out.join("checkpoint.previous");
    let kept = || {
        if dst.join(COORDINATOR_FILE).is_file() {
            format!("the last good checkpoint {} is kept", dst.display())
        } else {
            "no earlier checkpoint exists".into()
        }
    };
    let written = (|| {
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(&tmp)
            .map_err(|e| format!("cannot create {}: {e}", tmp.display()))?;
        beam.save(&tmp.join(BEAM_FILE)).map_err(|e| e.to_string())?;
        dem.save(&tmp.join(DEM_FILE)).map_err(|e| e.to_string())?;
        let state = CoordinatorState {
            step,
            interface: interface.clone(),
            frame,
            implicit: implicit.clone(),
            protocol: PROTOCOL_VERSION,
            model: identity.model.clone(),
            beam_name: identity.beam_name.clone(),
            dem_name: identity.dem_name.clone(),
            vertices: identity.vertices as u64,
            beam_file: sum_of(&tmp.join(BEAM_FILE))?,
            dem_file: sum_of(&tmp.join(DEM_FILE))?,
        };
        let path = tmp.join(COORDINATOR_FILE);
        std::fs::write(&path, snapshot::encode(&state))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        let _ = std::fs::remove_dir_all(&old);
        if dst.exists() {
            std::fs::rename(&dst, &old).map_err(|e| {
                format!(
                    "cannot move {} aside to {}: {e}",
                    dst.display(),
                    old.display()
                )
            })?;
        }
        if let Err(e) = std::fs::rename(&tmp, &dst) {
            // Put the last good one back where a restart looks for it.
            let _ = std::fs::rename(&old, &dst);
            return Err(format!(
                "cannot rename {} to {}: {e}",
                tmp.display(),
                dst.display()
            ));
        }
        let _ = std::fs::remove_dir_all(&old);
        Ok::<(), String>(())
    })();
    written.map_err(|e| {
        let _ = std::fs::remove_dir_all(&tmp);
        format!("checkpoint after step {step} not written: {e}; {}", kept())
    })
}

/// A checkpoint folder whose files were all verified.
#[derive(Debug)]
pub struct Checkpoint {
    /// The folder.
    pub dir: PathBuf,
    /// Its coordinator part.
    pub state: CoordinatorState,
}

impl Checkpoint {
    /// Read and verify the checkpoint folder `dir` for a run of `scene`, before any participant
    /// starts: `coordinator.state` is a snapshot of this format, of this protocol version and
    /// of this scene's model; both state files have the length and checksum it recorded.
    pub fn open(dir: &Path, scene: &Scene) -> Result<Checkpoint, String> {
        let file = dir.join(COORDINATOR_FILE);
        let refuse = |why: String| format!("checkpoint {}: {why}", file.display());
        if !dir.is_dir() {
            return Err(format!(
                "checkpoint {}: not a folder (give the `checkpoint` folder of an earlier run's \
                 output)",
                dir.display()
            ));
        }
        let bytes = std::fs::read(&file).map_err(|e| refuse(format!("cannot read it: {e}")))?;
        let state: CoordinatorState =
            snapshot::decode(&bytes).map_err(|e| refuse(e.to_string()))?;
        if state.protocol != PROTOCOL_VERSION {
            return Err(refuse(format!(
                "written by a coordinator of protocol version {}, this one speaks {}",
                state.protocol, PROTOCOL_VERSION
            )));
        }
        let model = model_of(scene);
        if state.model != model {
            let keys = |m: &[(String, u64)]| m.iter().map(|(k, _)| k.clone()).collect::<Vec<_>>();
            let mut differ: Vec<String> = keys(&model)
                .into_iter()
                .chain(keys(&state.model))
                .filter(|k| {
                    model.iter().find(|(m, _)| m == k) != state.model.iter().find(|(m, _)| m == k)
                })
                .map(|k| format!("`{k}`"))
                .collect();
            differ.dedup();
            differ.sort();
            differ.dedup();
            return Err(refuse(format!(
                "written for another scene: its {} differ from {}'s (a restart may change only \
                 {} and the coupling's transport settings)",
                differ.join(", "),
                scene.source,
                FREE_KEYS.map(|k| format!("`{k}`")).join(", ")
            )));
        }
        for (name, recorded) in [(BEAM_FILE, &state.beam_file), (DEM_FILE, &state.dem_file)] {
            let path = dir.join(name);
            let found = sum_of(&path).map_err(|e| format!("checkpoint: {e}"))?;
            if found.len != recorded.len {
                return Err(format!(
                    "checkpoint {}: truncated or extended: {} bytes, {} were written",
                    path.display(),
                    found.len,
                    recorded.len
                ));
            }
            if found.checksum != recorded.checksum {
                return Err(format!(
                    "checkpoint {}: corrupted: its checksum is {:016x}, {:016x} was written",
                    path.display(),
                    found.checksum,
                    recorded.checksum
                ));
            }
        }
        Ok(Checkpoint {
            dir: dir.to_path_buf(),
            state,
        })
    }

    /// Refuse the checkpoint unless the participants that introduced themselves are the ones
    /// that wrote it (checked after the handshake, before they restore).
    pub fn check_solvers(&self, now: &Identity) -> Result<(), String> {
        let s = &self.state;
        let file = self.dir.join(COORDINATOR_FILE);
        for (role, then, now) in [
            ("beam", &s.beam_name, &now.beam_name),
            ("dem", &s.dem_name, &now.dem_name),
        ] {
            if then != now {
                return Err(format!(
                    "checkpoint {}: written by the {role} solver `{then}`, this run's is `{now}`",
                    file.display()
                ));
            }
        }
        if s.vertices != now.vertices as u64 || s.interface.position.len() != now.vertices {
            return Err(format!(
                "checkpoint {}: it has {} interface vertices, the scene {}",
                file.display(),
                s.vertices,
                now.vertices
            ));
        }
        Ok(())
    }

    /// The beam's state file.
    pub fn beam_file(&self) -> PathBuf {
        self.dir.join(BEAM_FILE)
    }

    /// The DEM's state file.
    pub fn dem_file(&self) -> PathBuf {
        self.dir.join(DEM_FILE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A checkpoint folder of `scene` holding `state` (with the file sums filled in).
    fn folder(name: &str, mut state: CoordinatorState) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("gleb-ckpt-unit-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in [BEAM_FILE, DEM_FILE] {
            std::fs::write(dir.join(f), snapshot::encode(&1.5_f64)).unwrap();
        }
        state.beam_file = sum_of(&dir.join(BEAM_FILE)).unwrap();
        state.dem_file = sum_of(&dir.join(DEM_FILE)).unwrap();
        std::fs::write(dir.join(COORDINATOR_FILE), snapshot::encode(&state)).unwrap();
        dir
    }

    fn state(scene: &Scene) -> CoordinatorState {
        let sum = FileSum {
            len: 0,
            checksum: 0,
        };
        CoordinatorState {
            step: 10,
            interface: InterfaceState::new(5),
            frame: 0,
            implicit: crate::implicit::Memory::default(),
            protocol: PROTOCOL_VERSION,
            model: model_of(scene),
            beam_name: "dummy-beam".into(),
            dem_name: "dummy-layer".into(),
            vertices: 5,
            beam_file: sum.clone(),
            dem_file: sum,
        }
    }

    #[test]
    fn another_protocol_or_solver_is_refused() {
        let scene = Scene::load("dummy-oscillator", &[]).unwrap();
        let ok = folder("ok", state(&scene));
        let ckpt = Checkpoint::open(&ok, &scene).unwrap();
        let id = |beam: &str, n| Identity::new(&scene, beam, "dummy-layer", n);
        ckpt.check_solvers(&id("dummy-beam", 5)).unwrap();
        let e = ckpt.check_solvers(&id("modal-beam", 5)).unwrap_err();
        assert!(
            e.contains("coordinator.state: written by the beam solver `dummy-beam`, this run's is `modal-beam`"),
            "{e}"
        );
        let e = ckpt.check_solvers(&id("dummy-beam", 6)).unwrap_err();
        assert!(
            e.contains("it has 5 interface vertices, the scene 6"),
            "{e}"
        );
        let old = folder(
            "old",
            CoordinatorState {
                protocol: PROTOCOL_VERSION - 1,
                ..state(&scene)
            },
        );
        let e = Checkpoint::open(&old, &scene).unwrap_err();
        assert!(
            e.contains("coordinator.state: written by a coordinator of protocol version"),
            "{e}"
        );
        // A restart may run longer and write other output; not change the model.
        let longer = Scene::load(
            "dummy-oscillator",
            &["duration=9.0".into(), "output.interval=0.1".into()],
        )
        .unwrap();
        assert!(Checkpoint::open(&ok, &longer).is_ok());
        let other = Scene::load("dummy-oscillator", &["dummy.vertices=6".into()]).unwrap();
        let e = Checkpoint::open(&ok, &other).unwrap_err();
        assert!(
            e.contains("written for another scene: its `dummy` differ"),
            "{e}"
        );
    }
}
