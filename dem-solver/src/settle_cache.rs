//! The cache of settled packings.
//!
//! Generating and settling a layer is the same work for every run of a scene and every case of a
//! study that leaves the layer alone (a coupling step, a beam mesh, a scheme). The settled disks
//! depend only on the layer's [`LayerSpec`], the depth, gravity, the contact model, the settling
//! criterion and the solver's code, so they are stored under a key made of all of these (the
//! code as [`crate::SOURCE_ID`]) and reused when the key matches: the same disks, bit for bit,
//! as settling afresh would give (numbers are written so that they read back exactly).
//!
//! Where: `$GLEB_PACKING_CACHE` if set (`off` disables the cache), else
//! `$XDG_CACHE_HOME/gleb/packings`, else `$HOME/.cache/gleb/packings`; no cache if none is
//! known. A cache that cannot be read or written costs the settling, never the run: an entry
//! that does not parse or whose stored key differs is settled afresh and overwritten, a write
//! that fails is reported on stderr.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::body::DiskInit;
use crate::contact_law::ContactModel;
use crate::packing::{self, LayerSpec, SettleSpec};

/// The environment variable naming the cache folder (`off`: no cache).
pub const ENV: &str = "GLEB_PACKING_CACHE";

const FORMAT: &str = "gleb-dem-settled";
const VERSION: u32 = 1;

/// Off for this process (the coordinator's `--no-cache`), whatever the environment says.
static DISABLED: AtomicBool = AtomicBool::new(false);

/// Turn the cache off for this process; child processes need `ENV=off` (see [`child_env`]).
pub fn disable() {
    DISABLED.store(true, Ordering::Relaxed);
}

/// The variable to give a child process so that it bypasses the cache as this one does
/// (`None`: it inherits this process's environment unchanged).
pub fn child_env() -> Option<(&'static str, &'static str)> {
    DISABLED.load(Ordering::Relaxed).then_some((ENV, "off"))
}

/// The cache folder in use, if any.
pub fn location() -> Option<PathBuf> {
    if DISABLED.load(Ordering::Relaxed) {
        return None;
    }
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
    if let Some(dir) = var(ENV) {
        return (dir != "off").then(|| PathBuf::from(dir));
    }
    if let Some(xdg) = var("XDG_CACHE_HOME") {
        return Some(PathBuf::from(xdg).join("gleb").join("packings"));
    }
    var("HOME").map(|h| {
        PathBuf::from(h)
            .join(".cache")
            .join("gleb")
            .join("packings")
    })
}

/// Everything the settled layer depends on.
#[derive(Serialize)]
struct KeyParts<'a> {
    source_id: String,
    spec: &'a LayerSpec,
    depth: f64,
    gravity: [f64; 2],
    model: &'a ContactModel,
    settle: &'a SettleSpec,
}

/// The key of one settled layer: its inputs as text (stored in the entry and compared on a hit,
/// so a hash collision cannot hand back another layer) and the file name it is kept under.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Key {
    text: String,
}

impl Key {
    /// The key of settling the layer `spec` with these values.
    pub fn new(
        spec: &LayerSpec,
        depth: f64,
        gravity: [f64; 2],
        model: &ContactModel,
        settle: &SettleSpec,
    ) -> Key {
        let parts = KeyParts {
            source_id: format!("{:016x}", crate::SOURCE_ID),
            spec,
            depth,
            gravity,
            model,
            settle,
        };
        Key {
            text: serde_json::to_string(&parts).expect("plain values serialize"),
        }
    }

    /// The entry's file name: the FNV-1a hash of the key.
    pub fn file_name(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in self.text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("settled-{h:016x}.json")
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    format: String,
    version: u32,
    key: String,
    settle_time: f64,
    kinetic_energy_per_disk: f64,
    disks: Vec<DiskInit>,
}

/// Where a settled layer came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Read from the cache.
    Cache,
    /// Settled now (and stored, if there is a cache).
    Settled,
}

/// The entry of `key` in `dir`, if it is there and is that key's.
pub fn lookup(dir: &Path, key: &Key) -> Option<Vec<DiskInit>> {
    let path = dir.join(key.file_name());
    let text = std::fs::read_to_string(&path).ok()?;
    match serde_json::from_str::<Entry>(&text) {
        Ok(e) if e.format == FORMAT && e.version == VERSION && e.key == key.text => Some(e.disks),
        Ok(_) => None,
        Err(e) => {
            eprintln!(
                "dem: ignoring the packing cache entry {}: {e}; settling afresh",
                path.display()
            );
            None
        }
    }
}

/// Store a settled layer under `key` in `dir` (written beside and renamed, so a reader never
/// sees half an entry and two runs storing the same key at once both leave a whole one).
pub fn store(dir: &Path, key: &Key, settled: &packing::Settled) -> Result<PathBuf, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let entry = Entry {
        format: FORMAT.into(),
        version: VERSION,
        key: key.text.clone(),
        settle_time: settled.time,
        kinetic_energy_per_disk: settled.kinetic_energy_per_disk,
        disks: settled.disks.clone(),
    };
    let text = serde_json::to_string(&entry).map_err(|e| e.to_string())?;
    let path = dir.join(key.file_name());
    let partial = dir.join(format!(
        "{}.{}.partial",
        key.file_name(),
        std::process::id()
    ));
    std::fs::write(&partial, text).map_err(|e| format!("{}: {e}", partial.display()))?;
    std::fs::rename(&partial, &path).map_err(|e| {
        let _ = std::fs::remove_file(&partial);
        format!("{}: {e}", path.display())
    })?;
    Ok(path)
}

/// Settle the `placed` disks of the layer `spec` as [`packing::settle`] does, through the cache
/// in `dir` (none: settle).
pub fn settle(
    placed: &[DiskInit],
    spec: &LayerSpec,
    depth: f64,
    gravity: [f64; 2],
    model: ContactModel,
    how: &SettleSpec,
    dir: Option<&Path>,
) -> Result<(Vec<DiskInit>, Source), String> {
    let key = Key::new(spec, depth, gravity, &model, how);
    if let Some(dir) = dir
        && let Some(disks) = lookup(dir, &key)
    {
        if packing::progress() {
            eprintln!(
                "dem: {} settled disks from the packing cache ({})",
                disks.len(),
                dir.join(key.file_name()).display()
            );
        }
        return Ok((disks, Source::Cache));
    }
    let settled = packing::settle(placed, spec, depth, gravity, model, how)?;
    if let Some(dir) = dir
        && let Err(e) = store(dir, &key, &settled)
    {
        eprintln!("dem: cannot store the settled packing in the cache: {e}");
    }
    Ok((settled.disks, Source::Settled))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ContactConfig;
    use crate::packing::{LayerCount, PackingKind, RadiusSpec};

    fn layer() -> (LayerSpec, ContactModel) {
        let spec = LayerSpec {
            kind: PackingKind::Random,
            seed: 3,
            x0: 0.0,
            x1: 0.01,
            floor: 0.0,
            count: LayerCount::Layers(3),
            radius: RadiusSpec::Uniform(4e-4, 6e-4),
            density: 2500.0,
        };
        let contact: ContactConfig = toml::from_str(
            "law = \"linear\"\nnormal_stiffness = 1e4\nrestitution = 0.5\nfriction = 0.5",
        )
        .expect("a contact table");
        (spec, contact.model().expect("a linear law"))
    }

    fn temp_dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("gleb-settle-cache-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_cached_layer_is_the_settled_one_bit_for_bit() {
        let (spec, model) = layer();
        let placed = packing::generate(&spec);
        let how = SettleSpec::default();
        let g = [0.0, -9.81];
        let dir = temp_dir("hit");
        let (fresh, s1) = settle(&placed, &spec, 0.01, g, model, &how, Some(&dir)).unwrap();
        let (cached, s2) = settle(&placed, &spec, 0.01, g, model, &how, Some(&dir)).unwrap();
        let (none, s3) = settle(&placed, &spec, 0.01, g, model, &how, None).unwrap();
        assert_eq!(
            (s1, s2, s3),
            (Source::Settled, Source::Cache, Source::Settled)
        );
        let bits = |d: &[DiskInit]| -> Vec<u64> {
            d.iter()
                .flat_map(|p| [p.x, p.y, p.radius, p.density, p.vx, p.vy, p.omega])
                .map(f64::to_bits)
                .collect()
        };
        assert_eq!(bits(&fresh), bits(&cached));
        assert_eq!(bits(&fresh), bits(&none));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn another_input_misses_and_a_damaged_entry_is_settled_afresh() {
        let (spec, model) = layer();
        let how = SettleSpec::default();
        let g = [0.0, -9.81];
        let a = Key::new(&spec, 0.01, g, &model, &how);
        let deeper = Key::new(&spec, 0.02, g, &model, &how);
        let other_seed = Key::new(&LayerSpec { seed: 4, ..spec }, 0.01, g, &model, &how);
        assert_ne!(a.file_name(), deeper.file_name());
        assert_ne!(a.file_name(), other_seed.file_name());

        let dir = temp_dir("damaged");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join(a.file_name()),
            "{\"format\": \"gleb-dem-settled\", tru",
        )
        .unwrap();
        assert!(lookup(&dir, &a).is_none());
        let placed = packing::generate(&spec);
        let (_, source) = settle(&placed, &spec, 0.01, g, model, &how, Some(&dir)).unwrap();
        assert_eq!(source, Source::Settled);
        assert!(lookup(&dir, &a).is_some(), "the damaged entry is replaced");
        // An entry stored under another key's name (a collision) is not handed back.
        std::fs::copy(dir.join(a.file_name()), dir.join(deeper.file_name())).unwrap();
        assert!(lookup(&dir, &deeper).is_none());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
