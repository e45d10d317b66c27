//! The service topology a participant implements: per participant two publish-subscribe
//! services (`<name>/command`, `<name>/reply`) and two event services, their settings, and the
//! ports and inboxes over them.

use std::time::Instant;

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use super::{Cadence, Domain, INITIAL_SLICE, LIVENESS_PERIOD, Schedule, Wait};
use crate::client::LinkError;
use crate::wire::{Header, wall_clock_ns};

pub(super) type Pub = Publisher<ipc::Service, [f64], Header>;
pub(super) type Sub = Subscriber<ipc::Service, [f64], Header>;

pub(super) fn transport<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> LinkError + '_ {
    move |e| LinkError::Transport(format!("{what}: {e:?}"))
}

pub(super) fn service_name(participant: &str, what: &str) -> Result<ServiceName, LinkError> {
    ServiceName::new(&format!("gleb/{participant}/{what}")).map_err(transport("service name"))
}

/// The receiving half of a link: a subscriber, the event that wakes it when blocked, and the
/// prediction of how long the next wait will be.
pub(super) struct Inbox {
    /// The service's name, for messages.
    pub(super) name: String,
    /// The run's secret: a message without it is refused.
    pub(super) secret: u32,
    pub(super) subscriber: Sub,
    pub(super) listener: Listener<ipc::Service>,
    /// When messages on this inbox have lately come (the prediction for the next one).
    pub(super) cadence: std::cell::Cell<Cadence>,
}

/// The four ports one side of a link needs.
pub(super) struct Ports {
    /// The run's secret, stamped on every message sent.
    pub(super) secret: u32,
    pub(super) publisher: Pub,
    pub(super) notifier: Notifier<ipc::Service>,
    pub(super) inbox: Inbox,
}

pub(super) type PubSubFactory =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [f64], Header>;
pub(super) type EventFactory = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

/// The services of one participant's link.
pub(super) struct Services {
    /// The participant's role, the middle of the service names.
    pub(super) participant: String,
    pub(super) command: PubSubFactory,
    pub(super) reply: PubSubFactory,
    pub(super) command_event: EventFactory,
    pub(super) reply_event: EventFactory,
}

/// The message service `what` of `participant`. Replies have two subscribers: the coordinator
/// and, when inputs are routed, the partner; a subscriber keeps the last eight messages (a
/// partner reads a reply one or two commands after it was sent, frames and saves between).
pub(super) fn pubsub_service(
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
pub(super) fn event_service(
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

pub(super) fn services(
    node: &Node<ipc::Service>,
    participant: &str,
    create: bool,
) -> Result<Services, LinkError> {
    Ok(Services {
        participant: participant.to_string(),
        command: pubsub_service(node, participant, "command", create)?,
        reply: pubsub_service(node, participant, "reply", create)?,
        command_event: event_service(node, participant, "command-event", create)?,
        reply_event: event_service(node, participant, "reply-event", create)?,
    })
}

pub(super) fn node(domain: &Domain, name: &str) -> Result<Node<ipc::Service>, LinkError> {
    let cfg = domain.config()?;
    NodeBuilder::new()
        .name(&NodeName::new(name).map_err(transport("node name"))?)
        .config(&cfg)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(transport("create node"))
}

impl Ports {
    pub(super) fn new(
        s: &Services,
        coordinator_side: bool,
        secret: u32,
    ) -> Result<Ports, LinkError> {
        let (out, inn, out_ev, in_ev, what) = if coordinator_side {
            (
                &s.command,
                &s.reply,
                &s.command_event,
                &s.reply_event,
                "reply",
            )
        } else {
            (
                &s.reply,
                &s.command,
                &s.reply_event,
                &s.command_event,
                "command",
            )
        };
        Ok(Ports {
            secret,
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
            inbox: Inbox::new(
                &format!("gleb/{}/{what}", s.participant),
                secret,
                inn,
                in_ev,
            )?,
        })
    }

    /// Publish a message of `len` values written in place by `fill`, which also completes the
    /// header (a reply's status is known only once its payload is written).
    pub(super) fn publish(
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
        header.secret = self.secret;
        *sample.user_header_mut() = header;
        sample.send().map_err(transport("send"))?;
        self.notifier.notify().map_err(transport("notify"))?;
        Ok(())
    }
}

impl Inbox {
    pub(super) fn new(
        name: &str,
        secret: u32,
        messages: &PubSubFactory,
        events: &EventFactory,
    ) -> Result<Inbox, LinkError> {
        Ok(Inbox {
            name: name.to_string(),
            secret,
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
    pub(super) fn wait(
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
                if sample.user_header().secret != self.secret {
                    // Only a process outside the run can publish such a message: nothing of
                    // it is read, and the run stops (a run whose services a stranger writes
                    // to cannot be trusted to go on).
                    return Err(LinkError::Transport(format!(
                        "a message on `{}` without the run's secret (kind {}, seq {}): refused; \
                         a process outside the run is publishing on its services",
                        self.name,
                        sample.user_header().kind,
                        sample.user_header().seq
                    )));
                }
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
