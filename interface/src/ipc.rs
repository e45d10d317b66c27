//! The iceoryx2 transport between the coordinator and a participant process.
//!
//! Per participant there are two publish-subscribe services carrying `[f64]` with a [`Header`]
//! as user header (`<name>/command`, `<name>/reply`) and two event services that wake a blocked
//! receiver. All services of one run live under a unique file prefix (a [`Domain`]), so
//! concurrent runs and parallel tests never see each other.
//!
//! A wait ([`Wait`]) sleeps through most of its predicted length, polls near its end, and then
//! blocks on the event with a short timeout, checking between timeouts that the partner is still
//! alive: the coordinator asks the operating system about its child, the participant watches its
//! parent. A dead partner is noticed within [`LIVENESS_PERIOD`] of the wait's blocking. Every
//! message carries the time it was published, so the coordinator can report how long delivery
//! took.
//!
//! A participant told to [`Kind::Connect`] also subscribes to its partner's replies (each reply
//! service has two subscribers, the coordinator and the partner) and completes the commands that
//! route inputs from them ([`crate::route`]) before its solver sees them.
//!
//! Writes go straight into the loaned sample and reads come straight from the received sample
//! (zero-copy); routing a field from one participant to the other copies it once.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2_bb_system_types::file_name::FileName;

use crate::Participant;
use crate::client::{Link, LinkError};
use crate::route::{Lookup, PartnerReplies, complete};
use crate::serve::Server;
use crate::wire::{CAPABILITY_ROUTES, Header, Kind, latency_ns, wall_clock_ns};

/// How often a blocked waiter checks that its partner is alive.
pub const LIVENESS_PERIOD: Duration = Duration::from_millis(20);

/// How long a participant may take to connect after its process starts: it builds its model
/// first (a DEM settles its packing), which can take minutes; a participant that dies meanwhile
/// is noticed at once, so the bound only catches one that hangs.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(1800);

/// How much earlier than a predicted message a napping waiter wakes: a timer wake-up on these
/// virtual machines takes some tens of microseconds.
const WAKE_MARGIN: Duration = Duration::from_micros(100);

/// The share of a predicted wait slept through before polling starts. The prediction is the
/// shortest of the recent waits, and a coupled solver's steps take nearly the same time each, so
/// the nap rarely outlasts the message; the polling it leaves is what a partner on the same core
/// loses.
const NAP_SHARE: f64 = 0.9;

/// A late wait sleeps until this multiple of the interval after the last message: a quarter
/// of a coupling step after the next one is due. Measured on the paper-size scene, serial
/// schemes on two CPUs: the beam took the DEM's reply 1.4-1.9 us (median) after it was sent
/// instead of 4.7-9.5 us with the coordinator polling for the same reply on the beam's core.
const LATE_SHARE: f64 = 1.25;

/// Polling lasts until this multiple of the predicted wait (plus the spin budget): compute
/// times jitter by tens of percent on these machines, and a message that arrives after the
/// waiter has blocked costs a wake-up.
const POLL_SHARE: f64 = 1.5;

/// Initial slice capacity of a publisher, in `f64`; it grows by powers of two.
const INITIAL_SLICE: usize = 4096;

/// How a process waits for its next message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wait {
    /// Sleep through most of the predicted wait, then poll (yielding the core between polls)
    /// until a while after the message was due plus `spin`, then block. For a process whose
    /// core may be busy with a computing partner while it waits: the nap leaves the partner the
    /// core, and a poll that finds nothing yields it back at once.
    Poll {
        /// Extra polling beyond the prediction before blocking.
        spin: Duration,
    },
    /// Poll from the start, without the nap, then block as `Poll` does. For a process alone on
    /// its core, where polling disturbs nobody and a nap could end late.
    Spin {
        /// Extra polling beyond the prediction before blocking.
        spin: Duration,
    },
}

impl Wait {
    /// The policy called `name` on the command line, polling with `spin` where it polls.
    pub fn parse(name: &str, spin: Duration) -> Option<Wait> {
        match name {
            "poll" => Some(Wait::Poll { spin }),
            "spin" => Some(Wait::Spin { spin }),
            _ => None,
        }
    }

    /// The polling budget beyond the prediction.
    pub fn spin(self) -> Duration {
        match self {
            Wait::Poll { spin } | Wait::Spin { spin } => spin,
        }
    }

    /// The name used on the command line (`--wait`).
    pub fn name(self) -> &'static str {
        match self {
            Wait::Poll { .. } => "poll",
            Wait::Spin { .. } => "spin",
        }
    }
}

type Pub = Publisher<ipc::Service, [f64], Header>;
type Sub = Subscriber<ipc::Service, [f64], Header>;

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

fn collect_with_prefix(dir: &std::path::Path, prefix: &str, found: &mut Vec<PathBuf>) {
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

fn transport<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> LinkError + '_ {
    move |e| LinkError::Transport(format!("{what}: {e:?}"))
}

fn service_name(participant: &str, what: &str) -> Result<ServiceName, LinkError> {
    ServiceName::new(&format!("gleb/{participant}/{what}")).map_err(transport("service name"))
}

/// The receiving half of a link: a subscriber, the event that wakes it when blocked, and the
/// prediction of how long the next wait will be.
struct Inbox {
    subscriber: Sub,
    listener: Listener<ipc::Service>,
    /// When messages on this inbox have lately come (the prediction for the next one).
    cadence: std::cell::Cell<Cadence>,
}

/// The four ports one side of a link needs.
struct Ports {
    publisher: Pub,
    notifier: Notifier<ipc::Service>,
    inbox: Inbox,
}

type PubSubFactory =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [f64], Header>;
type EventFactory = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

/// The services of one participant's link.
struct Services {
    command: PubSubFactory,
    reply: PubSubFactory,
    command_event: EventFactory,
    reply_event: EventFactory,
}

/// The message service `what` of `participant`. Replies have two subscribers: the coordinator
/// and, when inputs are routed, the partner; a subscriber keeps the last eight messages (a
/// partner reads a reply one or two commands after it was sent, frames and saves between).
fn pubsub_service(
    node: &Node<ipc::Service>,
    participant: &str,
    what: &str,
    create: bool,
) -> Result<PubSubFactory, LinkError> {
    let b = node
        .service_builder(&service_name(participant, what)?)
        .publish_subscribe::<[f64]>()
        .user_header::<Header>()
        .max_publishers(1)
        .max_subscribers(2)
        .history_size(0)
        .subscriber_max_buffer_size(8)
        .enable_safe_overflow(true);
    if create {
        b.create().map_err(transport("create service"))
    } else {
        b.open().map_err(transport("open service"))
    }
}

/// The event service `what` of `participant`.
fn event_service(
    node: &Node<ipc::Service>,
    participant: &str,
    what: &str,
    create: bool,
) -> Result<EventFactory, LinkError> {
    let b = node
        .service_builder(&service_name(participant, what)?)
        .event();
    if create {
        b.create().map_err(transport("create event"))
    } else {
        b.open().map_err(transport("open event"))
    }
}

fn services(
    node: &Node<ipc::Service>,
    participant: &str,
    create: bool,
) -> Result<Services, LinkError> {
    Ok(Services {
        command: pubsub_service(node, participant, "command", create)?,
        reply: pubsub_service(node, participant, "reply", create)?,
        command_event: event_service(node, participant, "command-event", create)?,
        reply_event: event_service(node, participant, "reply-event", create)?,
    })
}

fn node(domain: &Domain, name: &str) -> Result<Node<ipc::Service>, LinkError> {
    let cfg = domain.config()?;
    NodeBuilder::new()
        .name(&NodeName::new(name).map_err(transport("node name"))?)
        .config(&cfg)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(transport("create node"))
}

impl Ports {
    fn new(s: &Services, coordinator_side: bool) -> Result<Ports, LinkError> {
        let (out, inn, out_ev, in_ev) = if coordinator_side {
            (&s.command, &s.reply, &s.command_event, &s.reply_event)
        } else {
            (&s.reply, &s.command, &s.reply_event, &s.command_event)
        };
        Ok(Ports {
            publisher: out
                .publisher_builder()
                .initial_max_slice_len(INITIAL_SLICE)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(transport("create publisher"))?,
            notifier: out_ev
                .notifier_builder()
                .create()
                .map_err(transport("create notifier"))?,
            inbox: Inbox::new(inn, in_ev)?,
        })
    }

    /// Publish a message of `len` values written in place by `fill`, which also completes the
    /// header (a reply's status is known only once its payload is written).
    fn publish(
        &self,
        len: usize,
        fill: impl FnOnce(&mut Header, &mut [f64]),
    ) -> Result<(), LinkError> {
        let uninit = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(transport("loan sample"))?;
        let mut sample = uninit.write_from_fn(|_| 0.0);
        let mut header = Header::default();
        fill(&mut header, sample.payload_mut());
        header.sent_ns = wall_clock_ns();
        *sample.user_header_mut() = header;
        sample.send().map_err(transport("send"))?;
        self.notifier.notify().map_err(transport("notify"))?;
        Ok(())
    }
}

impl Inbox {
    fn new(messages: &PubSubFactory, events: &EventFactory) -> Result<Inbox, LinkError> {
        Ok(Inbox {
            subscriber: messages
                .subscriber_builder()
                .create()
                .map_err(transport("create subscriber"))?,
            listener: events
                .listener_builder()
                .create()
                .map_err(transport("create listener"))?,
            cadence: std::cell::Cell::new(Cadence::default()),
        })
    }

    /// Wait for a message, calling `alive` at least every [`LIVENESS_PERIOD`] while blocked.
    ///
    /// The wait knows when the message is due from the sender's cadence (see [`Cadence`]): a
    /// `Poll` wait first sleeps through most of the interval, so the process is awake and
    /// polling when the message is due; it polls, yielding its core between polls, until half
    /// an interval past the due time plus `spin`; after that it blocks on the event. On two
    /// cores this keeps a waiter from stealing the core of a partner that computes while saving
    /// the tens of microseconds a blocked process takes to wake.
    ///
    /// A `late` wait is one nobody is waiting on the caller for: it sleeps until a while after
    /// the message is due ([`LATE_SHARE`]) and then looks again at the same pace instead of
    /// polling, so it does not compete for a core with another process waiting for the same
    /// message (the coordinator and a participant taking the other's reply as its routed
    /// input). Intervals too short to sleep through are polled.
    ///
    /// The nap is a plain sleep, not a timed wait on the event: iceoryx2's event is a socket
    /// whose receive timeout the kernel rounds up to a timer tick (4 ms at 250 Hz), so a nap
    /// on it always lasted until the notification and then paid the wake-up (measured: 70 us
    /// per reply of the paper-size scene, 8 % of its run time).
    fn wait(
        &self,
        how: Wait,
        late: bool,
        mut alive: impl FnMut() -> Result<(), LinkError>,
    ) -> Result<iceoryx2::sample::Sample<ipc::Service, [f64], Header>, LinkError> {
        let start = Instant::now();
        let cadence = self.cadence.get();
        let Schedule {
            nap,
            poll_until,
            between_polls,
        } = cadence.plan(how, late, wall_clock_ns());
        let nap_until = start + nap;
        let mut checked = start;
        loop {
            if let Some(sample) = self.subscriber.receive().map_err(transport("receive"))? {
                self.cadence
                    .set(cadence.after(sample.user_header().sent_ns));
                return Ok(sample);
            }
            let waited = start.elapsed();
            if waited < nap {
                alive()?;
                std::thread::sleep(
                    nap_until
                        .saturating_duration_since(Instant::now())
                        .min(LIVENESS_PERIOD),
                );
                continue;
            }
            if waited < poll_until {
                if between_polls.is_zero() {
                    // A long poll (a long predicted wait) still looks at the partner.
                    if checked.elapsed() >= LIVENESS_PERIOD {
                        alive()?;
                        checked = Instant::now();
                    }
                    std::thread::yield_now();
                } else {
                    alive()?;
                    std::thread::sleep(between_polls.min(LIVENESS_PERIOD));
                }
                continue;
            }
            alive()?;
            // Drain the notification, then loop to receive: a pending notification must not be
            // mistaken for a message, and a message may arrive before its notification.
            match self.listener.timed_wait(|_| {}, LIVENESS_PERIOD) {
                // A signal (Ctrl-C) cut the wait short: loop, so `alive` says what it means.
                Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                Err(e) => return Err(transport("wait")(e)),
            }
        }
    }
}

/// When the next message on an inbox is due, from its sender's cadence: the last message's send
/// stamp plus the shortest of the last few intervals between stamps. Coupled solvers send once
/// per coupling step, each step taking nearly the same time, so the interval is steady; the
/// shortest of the last few keeps one long step (an output step, a slow start) from making the
/// waiter sleep through the next message. Timed from the sender's stamps rather than from the
/// start of the wait, so a wait that begins late (its own command came late) does not sleep
/// too long, and a message received late does not shorten the prediction.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Cadence {
    recent: [Duration; 3],
    next_slot: usize,
    /// Send stamp of the last message (0 before the first).
    last_sent_ns: u64,
}

impl Cadence {
    /// The predicted interval between messages (zero until three intervals are known).
    fn interval(&self) -> Duration {
        self.recent.iter().copied().min().unwrap_or_default()
    }

    /// The cadence after a message stamped `sent_ns`.
    fn after(mut self, sent_ns: u64) -> Cadence {
        if self.last_sent_ns != 0 {
            self.recent[self.next_slot] =
                Duration::from_nanos(sent_ns.saturating_sub(self.last_sent_ns));
            self.next_slot = (self.next_slot + 1) % self.recent.len();
        }
        self.last_sent_ns = sent_ns;
        self
    }

    /// How a wait starting at wall-clock `now_ns` goes.
    fn plan(&self, how: Wait, late: bool, now_ns: u64) -> Schedule {
        let interval = self.interval();
        let since = Duration::from_nanos(now_ns.saturating_sub(self.last_sent_ns));
        let poll_end = interval.mul_f64(POLL_SHARE) + how.spin();
        let nap_end = if late {
            interval.mul_f64(LATE_SHARE)
        } else {
            match how {
                Wait::Poll { .. } => interval.mul_f64(NAP_SHARE).saturating_sub(WAKE_MARGIN),
                Wait::Spin { .. } => Duration::ZERO,
            }
        };
        // A sleep lasts at least the timer slack and a wake-up: not worth it for less.
        let worth = |d: Duration| if d < WAKE_MARGIN { Duration::ZERO } else { d };
        Schedule {
            nap: worth(nap_end.saturating_sub(since)),
            poll_until: poll_end.max(nap_end).saturating_sub(since).max(how.spin()),
            // A late reply is not polled for but looked at again every quarter interval: a
            // poller would compete with the participant taking the same reply as its input.
            between_polls: if late {
                worth(interval.mul_f64(LATE_SHARE - 1.0))
            } else {
                Duration::ZERO
            },
        }
    }
}

/// How one wait goes, from its start: a nap, then polling (sleeping `between_polls` between
/// looks, or yielding the core if that is zero), then blocking on the event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Schedule {
    nap: Duration,
    poll_until: Duration,
    between_polls: Duration,
}

/// How a waiting side decides its partner is gone.
pub type Liveness = Box<dyn FnMut() -> Result<(), LinkError>>;

/// The coordinator's end of the link to one participant process.
pub struct IpcLink {
    ports: Ports,
    _services: Services,
    _node: Node<ipc::Service>,
    alive: Liveness,
    wait: Wait,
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
        let ports = Ports::new(&services, true)?;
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

    fn take_reply(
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

/// The environment variable through which the coordinator tells a participant its process id,
/// so a participant whose coordinator died before it started looking knows at once.
pub const COORDINATOR_PID_ENV: &str = "GLEB_COORDINATOR_PID";

/// How often a participant's watchdog thread looks whether its coordinator is still alive.
pub const PARENT_WATCH_PERIOD: Duration = Duration::from_millis(50);

/// Held while a participant creates or removes the run's shared-memory files, so the watchdog
/// does not remove them while the main thread creates them (and then leaves them behind).
static DOMAIN_FILES: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Start a thread that ends this process (status 1) within [`PARENT_WATCH_PERIOD`] of its
/// coordinator's death, whatever the main thread is doing (building or settling a model,
/// computing a step, writing output, waiting), and removes the run's shared-memory files on the
/// way out. The coordinator is the parent process: the one named by [`COORDINATOR_PID_ENV`]
/// if set, else the parent at the call. When the parent process dies the participant is
/// re-parented (to init or a subreaper), which `getppid` shows.
///
/// A thread rather than `PR_SET_PDEATHSIG`: that signal fires when the *thread* that spawned
/// the child ends (the coordinator may spawn from a worker thread), and a fatal signal would
/// leave the shared-memory files behind.
pub fn watch_coordinator(domain: Domain, name: String) {
    let expected = std::env::var(COORDINATOR_PID_ENV)
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .unwrap_or_else(std::os::unix::process::parent_id);
    let gone = move || {
        // Held until the process ends: the main thread creates no file past this point.
        let _files = DOMAIN_FILES.lock().unwrap_or_else(|e| e.into_inner());
        eprintln!(
            "participant {name}: the coordinator (pid {expected}) is gone; exiting and removing \
             the run's shared memory"
        );
        domain.remove_leftovers();
        std::process::exit(1);
    };
    if std::os::unix::process::parent_id() != expected {
        gone();
    }
    let spawned = std::thread::Builder::new()
        .name("coordinator-watch".into())
        .spawn(move || {
            loop {
                std::thread::sleep(PARENT_WATCH_PERIOD);
                if std::os::unix::process::parent_id() != expected {
                    gone();
                }
            }
        });
    if let Err(e) = spawned {
        eprintln!("participant: cannot start the coordinator watchdog: {e}");
    }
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
    let ports = Ports::new(&services, false)?;
    drop(files);
    let mut server = Server::with_capabilities(participant, capabilities);
    let parent = std::os::unix::process::parent_id();
    let mut coordinator_alive = || {
        if std::os::unix::process::parent_id() == parent {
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
struct Partner {
    name: String,
    inbox: Inbox,
    replies: PartnerReplies,
    _reply: PubSubFactory,
    _reply_event: EventFactory,
}

impl Partner {
    /// Subscribe to the replies of participant `name` (its services exist: the coordinator
    /// created them before starting any participant).
    fn open(node: &Node<ipc::Service>, name: &str) -> Result<Partner, LinkError> {
        let reply = pubsub_service(node, name, "reply", false)?;
        let reply_event = event_service(node, name, "reply-event", false)?;
        Ok(Partner {
            name: name.to_string(),
            inbox: Inbox::new(&reply, &reply_event)?,
            replies: PartnerReplies::default(),
            _reply: reply,
            _reply_event: reply_event,
        })
    }

    /// Receive the partner's replies until every route of `cmd` can be served.
    fn await_routes(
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

fn serve_loop<P: Participant>(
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
            match Partner::open(node, &header.text()) {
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

/// The `participant` subcommand every solver executable offers, so the coordinator can start it:
///
/// ```text
/// <solver> participant --scene FILE --domain PREFIX --name NAME [--out DIR] [--spin-us US]
///                       [--wait poll|spin]
/// ```
///
/// `args` are the arguments after `participant`; `build` makes the participant from the resolved
/// scene table (the same function the coordinator's monolithic mode calls). Returns the process
/// exit status: 0 after `Terminate`, 2 for a bad scene or arguments, 1 for a failure.
pub fn participant_main<P: Participant>(
    args: &[String],
    build: impl FnOnce(&str, &toml::Table, Option<PathBuf>) -> Result<P, crate::SceneError>,
) -> u8 {
    let mut scene = None;
    let mut domain = None;
    let mut name = None;
    let mut out = None;
    let mut spin_us: f64 = 30.0;
    let mut mode = "poll".to_string();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let Some(value) = it.next() else {
            eprintln!("participant: `{flag}` needs a value");
            return 2;
        };
        match flag.as_str() {
            "--scene" => scene = Some(PathBuf::from(value)),
            "--domain" => domain = Some(value.clone()),
            "--name" => name = Some(value.clone()),
            "--out" => out = Some(PathBuf::from(value)),
            "--spin-us" => match value.parse() {
                Ok(v) => spin_us = v,
                Err(_) => {
                    eprintln!("participant: --spin-us takes microseconds, got `{value}`");
                    return 2;
                }
            },
            "--wait" => mode = value.clone(),
            other => {
                eprintln!(
                    "participant: unknown option `{other}`; usage: participant --scene FILE \
                     --domain PREFIX --name NAME [--out DIR] [--spin-us US] [--wait poll|spin]"
                );
                return 2;
            }
        }
    }
    let (Some(scene), Some(domain), Some(name)) = (scene, domain, name) else {
        eprintln!("participant: --scene, --domain and --name are required");
        return 2;
    };
    // Before any heavy work: building the model (a DEM packing) may take long.
    watch_coordinator(
        Domain {
            prefix: domain.clone(),
        },
        name.clone(),
    );
    let source = scene.display().to_string();
    let table: toml::Table = match std::fs::read_to_string(&scene)
        .map_err(|e| e.to_string())
        .and_then(|t| t.parse::<toml::Table>().map_err(|e| e.to_string()))
    {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{source}: {e}");
            return 2;
        }
    };
    let participant = match build(&source, &table, out) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            return 2;
        }
    };
    let Some(wait) = Wait::parse(&mode, Duration::from_secs_f64(spin_us.max(0.0) * 1e-6)) else {
        eprintln!("participant: --wait takes `poll` or `spin`, got `{mode}`");
        return 2;
    };
    match serve(participant, &Domain { prefix: domain }, &name, wait) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("participant {name}: {e}");
            1
        }
    }
}

/// A stand-in for a participant's partner that publishes replies the coordinator writes itself,
/// so a conformance suite can route inputs to a lone participant: it opens the reply services of
/// participant `name` (created with [`IpcLink::create`], whose process is never started) as
/// their publisher.
pub struct FakePartner {
    publisher: Pub,
    notifier: Notifier<ipc::Service>,
    _reply: PubSubFactory,
    _reply_event: EventFactory,
    _node: Node<ipc::Service>,
}

impl FakePartner {
    /// Publish the replies of `name` in `domain`.
    pub fn open(domain: &Domain, name: &str) -> Result<FakePartner, LinkError> {
        let node = node(domain, &format!("fake-{name}"))?;
        let reply = pubsub_service(&node, name, "reply", false)?;
        let reply_event = event_service(&node, name, "reply-event", false)?;
        Ok(FakePartner {
            publisher: reply
                .publisher_builder()
                .initial_max_slice_len(INITIAL_SLICE)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(transport("create publisher"))?,
            notifier: reply_event
                .notifier_builder()
                .create()
                .map_err(transport("create notifier"))?,
            _reply: reply,
            _reply_event: reply_event,
            _node: node,
        })
    }

    /// Publish a reply with `header` and `data` (its `sent_ns` is stamped).
    pub fn reply(&self, header: &Header, data: &[f64]) -> Result<(), LinkError> {
        let uninit = self
            .publisher
            .loan_slice_uninit(data.len())
            .map_err(transport("loan sample"))?;
        let mut sample = uninit.write_from_fn(|i| data[i]);
        let mut h = *header;
        h.sent_ns = wall_clock_ns();
        *sample.user_header_mut() = h;
        sample.send().map_err(transport("send"))?;
        self.notifier.notify().map_err(transport("notify"))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    /// A cadence that has seen messages sent every `every_ms` ms, the last at `last_ms`.
    fn steady(every_ms: u64, last_ms: u64) -> Cadence {
        (0..4).rev().fold(Cadence::default(), |c, k| {
            c.after((last_ms - k * every_ms) * MS)
        })
    }

    #[test]
    fn one_long_interval_does_not_lengthen_the_next_nap() {
        let ms = Duration::from_millis;
        let mut c = Cadence::default();
        assert_eq!(
            c.interval(),
            Duration::ZERO,
            "no nap before anything is known"
        );
        c = steady(1, 100);
        assert_eq!(c.interval(), ms(1));
        // An output step or a slow start: the prediction stays with the usual interval.
        c = c.after(140 * MS);
        assert_eq!(c.interval(), ms(1));
        // A lasting change is followed once it fills the window.
        c = c.after(145 * MS).after(150 * MS).after(155 * MS);
        assert_eq!(c.interval(), ms(5));
    }

    /// The schedule of a wait: nap and polling end, both in us from its start, and the sleep
    /// between polls.
    fn schedule(nap: u64, poll_until: u64, between_polls: u64) -> Schedule {
        let us = Duration::from_micros;
        Schedule {
            nap: us(nap),
            poll_until: us(poll_until),
            between_polls: us(between_polls),
        }
    }

    #[test]
    fn a_wait_is_timed_from_the_last_message_not_from_its_own_start() {
        let poll = Wait::Poll {
            spin: Duration::from_micros(30),
        };
        let c = steady(1, 100);
        // Started at once after the last message: nap 0.9 ms less the wake margin.
        assert_eq!(c.plan(poll, false, 100 * MS), schedule(800, 1530, 0));
        // Started 0.5 ms late (its command came late): the message is still due at 101 ms.
        assert_eq!(
            c.plan(poll, false, 100 * MS + MS / 2),
            schedule(300, 1030, 0)
        );
        // Started after the message was due: no nap, poll at least the spin budget.
        assert_eq!(c.plan(poll, false, 103 * MS), schedule(0, 30, 0));
        // Alone on a core: never a nap.
        let spin = Wait::Spin {
            spin: Duration::from_micros(30),
        };
        assert_eq!(c.plan(spin, false, 100 * MS), schedule(0, 1530, 0));
    }

    #[test]
    fn a_late_wait_sleeps_past_the_due_time_unless_the_interval_is_short() {
        let poll = Wait::Poll {
            spin: Duration::from_micros(30),
        };
        // Wakes a quarter interval after the due time and looks again every quarter interval.
        assert_eq!(
            steady(1, 100).plan(poll, true, 100 * MS),
            schedule(1250, 1530, 250)
        );
        // Too short to sleep through (a sleep lasts the timer slack and a wake-up): polled.
        let fast = (0..4).fold(Cadence::default(), |c, k| c.after(1_000_000 + k * 20_000));
        assert_eq!(fast.plan(poll, true, 1_060_000), schedule(0, 60, 0));
    }
}
