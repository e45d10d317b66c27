//! Watching the process that started this one: a child that must not outlive its parent (a
//! participant its coordinator, a study's case its study) polls `getppid`, which changes once
//! the parent has died and the child was re-parented (to init or a subreaper).
//!
//! A thread rather than `PR_SET_PDEATHSIG`: that signal fires when the *thread* that spawned
//! the child ends (a parent may spawn from a worker thread), and a fatal signal would leave no
//! chance to clean up.

use std::time::Duration;

/// Whether this process's parent is still `parent`.
pub fn parent_is(parent: u32) -> bool {
    std::os::unix::process::parent_id() == parent
}

/// Run `on_gone` once this process's parent is no longer `parent`: at once on the calling
/// thread if it already is not, else from a thread named `name` that looks every `period`.
/// A thread that cannot start is reported on stderr (the process then runs unwatched).
pub fn watch_parent<F>(parent: u32, period: Duration, name: &str, on_gone: F)
where
    F: FnOnce() + Send + 'static,
{
    if !parent_is(parent) {
        on_gone();
        return;
    }
    let spawned = std::thread::Builder::new()
        .name(name.into())
        .spawn(move || {
            while parent_is(parent) {
                std::thread::sleep(period);
            }
            on_gone();
        });
    if let Err(e) = spawned {
        eprintln!(
            "warning: cannot start the {name} thread (the parent process is not watched): {e}"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    #[test]
    fn a_parent_that_is_not_ours_is_gone_at_once_on_the_calling_thread() {
        let (tx, rx) = mpsc::channel();
        let here = std::thread::current().id();
        // No process has this id.
        watch_parent(
            u32::MAX,
            Duration::from_millis(10),
            "test-watch",
            move || {
                tx.send(std::thread::current().id()).unwrap();
            },
        );
        assert_eq!(rx.try_recv(), Ok(here));
    }

    #[test]
    fn a_living_parent_is_not_reported() {
        let (tx, rx) = mpsc::channel::<()>();
        let parent = std::os::unix::process::parent_id();
        watch_parent(parent, Duration::from_millis(10), "test-watch", move || {
            let _ = tx.send(());
        });
        assert!(rx.recv_timeout(Duration::from_millis(50)).is_err());
    }
}
