//! A run's shared-memory domain (a unique file prefix) and its cleanup.

use std::path::PathBuf;

use iceoryx2::prelude::*;
use iceoryx2_bb_system_types::file_name::FileName;

use crate::client::LinkError;

/// The isolated namespace of one run: a unique iceoryx2 file prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Domain {
    /// The prefix of every shared-memory file of the run (letters, digits and `_`).
    pub prefix: String,
}

impl Domain {
    /// A fresh domain, unique to this process and moment.
    pub fn unique() -> Domain {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Domain {
            prefix: format!("gleb_{}_{:x}_{n}_", std::process::id(), nanos % (1 << 48)),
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
