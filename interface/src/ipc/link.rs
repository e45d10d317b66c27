//! The coordinator's side of one participant: an [`IpcLink`] over its services.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;

use super::{Domain, Ports, Services, Wait, node, services};
use crate::client::{Link, LinkError};
use crate::wire::Header;

/// How a waiting side decides its partner is gone.
pub type Liveness = Box<dyn FnMut() -> Result<(), LinkError>>;

/// The coordinator's end of the link to one participant process.
pub struct IpcLink {
    pub(super) ports: Ports,
    pub(super) _services: Services,
    pub(super) _node: Node<ipc::Service>,
    pub(super) alive: Liveness,
    pub(super) wait: Wait,
}

impl IpcLink {
    /// Create the services for participant `name` in `domain` (before its process starts).
    ///
    /// `alive` is called while waiting and returns an error once the participant is gone;
    /// `wait` is how the coordinator waits for this participant's replies.
    pub fn create(
        domain: &Domain,
        name: &str,
        wait: Wait,
        alive: Liveness,
    ) -> Result<IpcLink, LinkError> {
        let node = node(domain, &format!("coordinator-{name}"))?;
        let services = services(&node, name, true)?;
        let ports = Ports::new(&services, true, domain.secret)?;
        // The node-management segment and the folders iceoryx2 made readable by others: for
        // the run's user only (see `Domain::restrict`).
        domain.restrict().map_err(|e| {
            LinkError::Transport(format!(
                "cannot restrict the run's shared-memory files: {e}"
            ))
        })?;
        Ok(IpcLink {
            ports,
            _services: services,
            _node: node,
            alive,
            wait,
        })
    }

    /// Wait until the participant's ports exist (it has started and opened the services).
    pub fn connect(&mut self, timeout: Duration) -> Result<(), LinkError> {
        let start = Instant::now();
        loop {
            let subs = self
                ._services
                .command
                .dynamic_config()
                .number_of_subscribers();
            let pubs = self._services.reply.dynamic_config().number_of_publishers();
            if subs >= 1 && pubs >= 1 {
                return Ok(());
            }
            (self.alive)()?;
            if start.elapsed() > timeout {
                return Err(LinkError::Timeout {
                    waiting_for: "the participant to connect".into(),
                    after: timeout,
                });
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    pub(super) fn take_reply(
        &mut self,
        late: bool,
        header: &mut Header,
        data: &mut Vec<f64>,
    ) -> Result<(), LinkError> {
        let sample = self.ports.inbox.wait(self.wait, late, &mut self.alive)?;
        *header = *sample.user_header();
        data.clear();
        data.extend_from_slice(sample.payload());
        Ok(())
    }

    /// Replace the liveness check (e.g. once the child process handle exists).
    pub fn set_liveness(&mut self, alive: Liveness) {
        self.alive = alive;
    }
}

impl Link for IpcLink {
    fn send(&mut self, header: &Header, data: &[f64]) -> Result<(), LinkError> {
        self.ports.publish(data.len(), |out, dst| {
            *out = *header;
            dst.copy_from_slice(data);
        })
    }

    fn receive(&mut self, header: &mut Header, data: &mut Vec<f64>) -> Result<(), LinkError> {
        self.take_reply(false, header, data)
    }

    fn receive_late(&mut self, header: &mut Header, data: &mut Vec<f64>) -> Result<(), LinkError> {
        self.take_reply(true, header, data)
    }
}
