//! The participant's side: the serve loop that answers commands, routes partner replies, and
//! the watchdog that ends the process with its coordinator.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;

use super::{
    Domain, EventFactory, Inbox, Ports, PubSubFactory, Wait, event_service, node, pubsub_service,
    services,
};
use crate::Participant;
use crate::client::LinkError;
use crate::parent::{parent_is, watch_parent};
use crate::route::{Lookup, PartnerReplies, complete};
use crate::serve::Server;
use crate::wire::{CAPABILITY_ROUTES, Header, Kind, latency_ns, wall_clock_ns};

/// The environment variable through which the coordinator tells a participant its process id,
/// so a participant whose coordinator died before it started looking knows at once.
pub const COORDINATOR_PID_ENV: &str = "GLEB_COORDINATOR_PID";

/// How often a participant's watchdog thread looks whether its coordinator is still alive.
pub const PARENT_WATCH_PERIOD: Duration = Duration::from_millis(50);

/// Held while a participant creates or removes the run's shared-memory files, so the watchdog
/// does not remove them while the main thread creates them (and then leaves them behind).
pub(super) static DOMAIN_FILES: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Start a thread that ends this process (status 1) within [`PARENT_WATCH_PERIOD`] of its
/// coordinator's death, whatever the main thread is doing (building or settling a model,
/// computing a step, writing output, waiting), and removes the run's shared-memory files on the
/// way out ([`crate::parent::watch_parent`]). The coordinator is the parent process: the one
/// named by [`COORDINATOR_PID_ENV`] if set, else the parent at the call.
pub fn watch_coordinator(domain: Domain, name: String) {
    let expected = std::env::var(COORDINATOR_PID_ENV)
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .unwrap_or_else(std::os::unix::process::parent_id);
    watch_parent(
        expected,
        PARENT_WATCH_PERIOD,
        "coordinator-watch",
        move || {
            // Held until the process ends: the main thread creates no file past this point.
            let _files = DOMAIN_FILES.lock().unwrap_or_else(|e| e.into_inner());
            eprintln!(
                "participant {name}: the coordinator (pid {expected}) is gone; exiting and \
                 removing the run's shared memory"
            );
            domain.remove_leftovers();
            std::process::exit(1);
        },
    );
}

/// Run `participant` as the process `name` of `domain` until the coordinator sends `Terminate`
/// or goes away. Returns an error if the coordinator disappears mid-run.
pub fn serve<P: Participant>(
    participant: P,
    domain: &Domain,
    name: &str,
    wait: Wait,
) -> Result<(), LinkError> {
    serve_with(participant, domain, name, wait, CAPABILITY_ROUTES)
}

/// As [`serve`], announcing `capabilities` in the handshake: without [`CAPABILITY_ROUTES`] the
/// participant refuses [`Kind::Connect`] and the coordinator routes every input through itself
/// (what a participant of another implementation that cannot route does; tests use it).
pub fn serve_with<P: Participant>(
    participant: P,
    domain: &Domain,
    name: &str,
    wait: Wait,
    capabilities: u32,
) -> Result<(), LinkError> {
    let files = DOMAIN_FILES.lock().unwrap_or_else(|e| e.into_inner());
    let node = node(domain, &format!("participant-{name}"))?;
    let services = services(&node, name, false)?;
    let ports = Ports::new(&services, false, domain.secret)?;
    // This node's files, for the run's user only (see `Domain::restrict`).
    domain.restrict().map_err(|e| {
        LinkError::Transport(format!(
            "cannot restrict the run's shared-memory files: {e}"
        ))
    })?;
    drop(files);
    let mut server = Server::with_capabilities(participant, capabilities);
    let parent = std::os::unix::process::parent_id();
    let mut coordinator_alive = || {
        if parent_is(parent) {
            Ok(())
        } else {
            Err(LinkError::CoordinatorGone)
        }
    };
    let served = serve_loop(&mut server, &node, &ports, wait, &mut coordinator_alive);
    if served == Err(LinkError::CoordinatorGone) {
        // Nobody else will clean up after a coordinator that was killed: the participants close
        // their own ports and remove what is left of the run's domain on the way out.
        let _files = DOMAIN_FILES.lock().unwrap_or_else(|e| e.into_inner());
        drop(ports);
        drop(services);
        drop(node);
        domain.remove_leftovers();
    }
    served
}

/// The partner's replies, received directly: the source of routed inputs.
pub(super) struct Partner {
    pub(super) name: String,
    pub(super) inbox: Inbox,
    pub(super) replies: PartnerReplies,
    pub(super) _reply: PubSubFactory,
    pub(super) _reply_event: EventFactory,
}

impl Partner {
    /// Subscribe to the replies of participant `name` (its services exist: the coordinator
    /// created them before starting any participant).
    pub(super) fn open(
        node: &Node<ipc::Service>,
        name: &str,
        secret: u32,
    ) -> Result<Partner, LinkError> {
        let reply = pubsub_service(node, name, "reply", false)?;
        let reply_event = event_service(node, name, "reply-event", false)?;
        Ok(Partner {
            name: name.to_string(),
            inbox: Inbox::new(&format!("gleb/{name}/reply"), secret, &reply, &reply_event)?,
            replies: PartnerReplies::default(),
            _reply: reply,
            _reply_event: reply_event,
        })
    }

    /// Receive the partner's replies until every route of `cmd` can be served.
    pub(super) fn await_routes(
        &mut self,
        cmd: &Header,
        wait: Wait,
        alive: &mut impl FnMut() -> Result<(), LinkError>,
    ) -> Result<Result<(), String>, LinkError> {
        for r in cmd.routes() {
            loop {
                match self.replies.lookup(r.seq) {
                    Lookup::Ready => break,
                    Lookup::Gone(why) => {
                        return Ok(Err(format!("input from `{}` missing: {why}", self.name)));
                    }
                    Lookup::Pending => {
                        let sample = self.inbox.wait(wait, false, &mut *alive)?;
                        self.replies.push(sample.user_header(), sample.payload());
                    }
                }
            }
        }
        Ok(Ok(()))
    }
}

pub(super) fn serve_loop<P: Participant>(
    server: &mut Server<P>,
    node: &Node<ipc::Service>,
    ports: &Ports,
    wait: Wait,
    coordinator_alive: &mut impl FnMut() -> Result<(), LinkError>,
) -> Result<(), LinkError> {
    let mut partner: Option<Partner> = None;
    let mut full = Header::default();
    let mut full_payload = Vec::new();
    let mut scratch = Vec::new();
    // When the last reply went out (0 before the first): the participant is idle from then
    // until a command and its routed inputs are in.
    let mut free_since_ns: u64 = 0;
    let idle_since = |free_since_ns: u64| {
        if free_since_ns == 0 {
            0
        } else {
            wall_clock_ns().saturating_sub(free_since_ns)
        }
    };
    while !server.terminated() {
        let command = ports.inbox.wait(wait, false, &mut *coordinator_alive)?;
        let header = *command.user_header();
        let command_latency_ns = latency_ns(header.sent_ns.max(free_since_ns));
        let refuse = |why: String| {
            let mut reply = server.reply_header(&header);
            reply.kind = Kind::Error as u32;
            reply.command_latency_ns = command_latency_ns;
            reply.set_text(&why);
            ports.publish(reply.reply_len(), |out, _| *out = reply)
        };
        if header.kind() == Some(Kind::Connect) {
            if server.capabilities() & CAPABILITY_ROUTES == 0 {
                refuse("this participant does not take routed inputs".into())?;
                continue;
            }
            match Partner::open(node, &header.text(), ports.secret) {
                Ok(p) => {
                    partner = Some(p);
                    let mut reply = server.reply_header(&header);
                    reply.command_latency_ns = command_latency_ns;
                    ports.publish(0, |out, _| *out = reply)?;
                }
                Err(e) => refuse(format!("cannot connect to `{}`: {e}", header.text()))?,
            }
            continue;
        }
        let mut input_wait_ns = 0;
        let (cmd, payload): (&Header, &[f64]) = if header.route_count == 0 {
            (&header, command.payload())
        } else {
            let Some(partner) = partner.as_mut() else {
                refuse("the command routes inputs, but no partner is connected".into())?;
                continue;
            };
            let waiting = Instant::now();
            let ready = partner.await_routes(&header, wait, &mut *coordinator_alive)?;
            input_wait_ns = waiting.elapsed().as_nanos() as u64;
            let completed = ready.and_then(|()| {
                complete(
                    &header,
                    command.payload(),
                    &partner.replies,
                    &mut full,
                    &mut full_payload,
                    &mut scratch,
                )
            });
            if let Err(why) = completed {
                refuse(why)?;
                continue;
            }
            (&full, &full_payload)
        };
        let mut reply = server.reply_header(cmd);
        reply.command_latency_ns = command_latency_ns;
        reply.input_wait_ns = input_wait_ns;
        reply.idle_ns = idle_since(free_since_ns);
        ports.publish(reply.reply_len(), |out, out_payload| {
            server.handle(cmd, payload, &mut reply, out_payload);
            *out = reply;
        })?;
        free_since_ns = wall_clock_ns();
    }
    Ok(())
}
