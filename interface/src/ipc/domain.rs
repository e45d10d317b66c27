//! A run's shared-memory domain (a unique file prefix) and its cleanup.

use std::path::PathBuf;

use iceoryx2::prelude::*;
use iceoryx2_bb_system_types::file_name::FileName;

use crate::client::LinkError;

/// The environment variable through which the coordinator hands a participant the run's secret
/// ([`Domain::secret`], 8 hex digits): the environment, unlike the command line, is readable only
/// by the run's user.
pub const RUN_SECRET_ENV: &str = "GLEB_RUN_SECRET";

/// The isolated namespace of one run: a unique iceoryx2 file prefix, and the secret every
/// message of the run carries ([`crate::wire::Header::secret`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Domain {
    /// The prefix of every shared-memory file of the run (letters, digits and `_`).
    pub prefix: String,
    /// The run's secret: a message without it is refused (nonzero in a coupled run).
    pub secret: u32,
}

/// A secret from the operating system's randomness (`/dev/urandom`; failing that, the random
/// keys std seeds its hash maps with), never 0.
fn fresh_secret() -> u32 {
    use std::hash::{BuildHasher, Hasher};
    use std::io::Read;
    let mut b = [0u8; 4];
    let from_os = std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut b));
    let v = match from_os {
        Ok(()) => u32::from_le_bytes(b),
        Err(_) => std::collections::hash_map::RandomState::new()
            .build_hasher()
            .finish() as u32,
    };
    v.max(1)
}

impl Domain {
    /// The domain a participant was started in: the prefix from its command line, the secret
    /// from [`RUN_SECRET_ENV`]. A participant started by anything but the coordinator has no
    /// secret and is refused here, before it opens anything.
    pub fn of_participant(prefix: &str) -> Result<Domain, String> {
        let value = std::env::var(RUN_SECRET_ENV).map_err(|_| {
            format!(
                "{RUN_SECRET_ENV} is not set: a participant is started by the coordinator, which \
                 hands it the run's secret in the environment"
            )
        })?;
        let secret = u32::from_str_radix(value.trim(), 16)
            .ok()
            .filter(|s| *s != 0)
            .ok_or_else(|| {
                format!("{RUN_SECRET_ENV} must be 8 hex digits, not zero; got `{value}`")
            })?;
        Ok(Domain {
            prefix: prefix.to_string(),
            secret,
        })
    }

    /// The secret as handed over in [`RUN_SECRET_ENV`].
    pub fn secret_env(&self) -> String {
        format!("{:08x}", self.secret)
    }

    /// A fresh domain, unique to this process and moment, with a fresh secret.
    pub fn unique() -> Domain {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Domain {
            prefix: format!("gleb_{}_{:x}_{n}_", std::process::id(), nanos % (1 << 48)),
            secret: fresh_secret(),
        }
    }

    /// The iceoryx2 configuration of this domain.
    pub fn config(&self) -> Result<Config, LinkError> {
        let mut cfg = Config::default();
        cfg.global.prefix = FileName::new(self.prefix.as_bytes()).map_err(|e| {
            LinkError::Transport(format!("bad domain prefix {}: {e:?}", self.prefix))
        })?;
        Ok(cfg)
    }

    /// Shared-memory files of this domain that still exist (in `/dev/shm` and the iceoryx2
    /// root directory). Empty after a clean run and [`Domain::remove_leftovers`].
    pub fn leftovers(&self) -> Vec<PathBuf> {
        let mut found = Vec::new();
        for dir in [PathBuf::from("/dev/shm"), PathBuf::from("/tmp/iceoryx2")] {
            collect_with_prefix(&dir, &self.prefix, &mut found);
        }
        found
    }

    /// Take the group's and others' permissions off every file of the domain (and off the node
    /// folders holding them): iceoryx2 0.10 creates its shared memory and sockets for the owner
    /// only, but the per-prefix node-management segment for everyone (`rw-rw-rw-`) and its
    /// folders readable by the group. Called by each side once its node and ports exist.
    pub fn restrict(&self) -> std::io::Result<()> {
        use std::os::unix::fs::PermissionsExt;
        for path in self.leftovers() {
            let mut dirs = vec![path.clone()];
            if let Some(parent) = path.parent()
                && parent.parent().and_then(|p| p.file_name()) == Some("nodes".as_ref())
            {
                dirs.push(parent.to_path_buf());
            }
            for p in dirs {
                let Ok(meta) = std::fs::symlink_metadata(&p) else {
                    continue; // removed meanwhile (a node of a participant that ended)
                };
                let mode = meta.permissions().mode();
                if mode & 0o077 != 0 && !meta.file_type().is_symlink() {
                    match std::fs::set_permissions(
                        &p,
                        std::fs::Permissions::from_mode(mode & 0o700),
                    ) {
                        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    }

    /// Remove what iceoryx2 keeps by design after a clean exit (one small management segment per
    /// prefix) and anything a killed process left. Only call once no process of this domain is
    /// running.
    pub fn remove_leftovers(&self) {
        // First the proper way: iceoryx2 removes the resources of nodes whose process is dead.
        if let Ok(cfg) = self.config() {
            let _ = Node::<ipc::Service>::list(&cfg, |state| {
                if let NodeState::Dead(view) = state {
                    let _ = view.try_remove_stale_resources();
                }
                CallbackProgression::Continue
            });
        }
        // Then what is left by design (the management segment) or by a cleanup that failed;
        // a node directory emptied here goes too.
        for path in self.leftovers() {
            let _ = if path.is_dir() {
                std::fs::remove_dir_all(&path)
            } else {
                std::fs::remove_file(&path)
            };
            if let Some(parent) = path.parent()
                && parent.parent().and_then(|p| p.file_name()) == Some("nodes".as_ref())
            {
                let _ = std::fs::remove_dir(parent);
            }
        }
    }
}

/// The run prefix (`gleb_<pid>_<hex>_<n>_`, as [`Domain::unique`] makes it) a file name starts
/// with, and the pid of the coordinator that made it.
fn run_prefix(name: &str) -> Option<(String, u32)> {
    let mut parts = name.splitn(5, '_');
    let (gleb, pid, hex, n) = (parts.next()?, parts.next()?, parts.next()?, parts.next()?);
    parts.next()?;
    let ok = gleb == "gleb"
        && hex.chars().all(|c| c.is_ascii_hexdigit())
        && n.chars().all(|c| c.is_ascii_digit());
    let pid = pid.parse().ok().filter(|_| ok)?;
    Some((format!("gleb_{pid}_{hex}_{n}_"), pid))
}

/// Remove the shared-memory files of earlier runs that no process can remove any more: a run
/// whose coordinator was SIGKILLed after it created its first file and before it started a
/// participant leaves them (nobody else knows them). A run counts as dead when its coordinator's
/// pid is gone and iceoryx2 reports none of its nodes alive (its node monitoring works across
/// pid namespaces). Returns how many runs were cleaned. Called before a coupled run starts.
pub fn remove_dead_runs() -> usize {
    let mut found = Vec::new();
    for dir in [PathBuf::from("/dev/shm"), PathBuf::from("/tmp/iceoryx2")] {
        collect_with_prefix(&dir, "gleb_", &mut found);
    }
    let prefixes: std::collections::BTreeSet<(String, u32)> = found
        .iter()
        .filter_map(|p| run_prefix(&p.file_name()?.to_string_lossy()))
        .collect();
    let mut cleaned = 0;
    for (prefix, pid) in prefixes {
        if pid == std::process::id() || std::path::Path::new(&format!("/proc/{pid}")).exists() {
            continue;
        }
        let domain = Domain { prefix, secret: 0 };
        let Ok(cfg) = domain.config() else { continue };
        let mut alive = false;
        let listed = Node::<ipc::Service>::list(&cfg, |state| {
            if !matches!(state, NodeState::Dead(_)) {
                alive = true;
            }
            CallbackProgression::Continue
        });
        if listed.is_ok() && !alive {
            domain.remove_leftovers();
            cleaned += 1;
        }
    }
    cleaned
}

pub(super) fn collect_with_prefix(dir: &std::path::Path, prefix: &str, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        if name.to_string_lossy().starts_with(prefix) {
            found.push(path);
        } else if path.is_dir() {
            collect_with_prefix(&path, prefix, found);
        }
    }
}
