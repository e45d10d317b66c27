//! A stand-in partner for the conformance suite: publishes replies on a partner's services.

use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;

use super::{
    Domain, EventFactory, INITIAL_SLICE, Pub, PubSubFactory, event_service, node, pubsub_service,
    transport,
};
use crate::client::LinkError;
use crate::wire::{Header, wall_clock_ns};

/// A stand-in for a participant's partner that publishes replies the coordinator writes itself,
/// so a conformance suite can route inputs to a lone participant: it opens the reply services of
/// participant `name` (created with [`IpcLink::create`](super::IpcLink::create), whose process is never started) as
/// their publisher.
pub struct FakePartner {
    /// The run's secret, stamped on every reply.
    pub(super) secret: u32,
    pub(super) publisher: Pub,
    pub(super) notifier: Notifier<ipc::Service>,
    pub(super) _reply: PubSubFactory,
    pub(super) _reply_event: EventFactory,
    pub(super) _node: Node<ipc::Service>,
}

impl FakePartner {
    /// Publish the replies of `name` in `domain`.
    pub fn open(domain: &Domain, name: &str) -> Result<FakePartner, LinkError> {
        let node = node(domain, &format!("fake-{name}"))?;
        let reply = pubsub_service(&node, name, "reply", false)?;
        let reply_event = event_service(&node, name, "reply-event", false)?;
        Ok(FakePartner {
            secret: domain.secret,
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
        h.secret = self.secret;
        *sample.user_header_mut() = h;
        sample.send().map_err(transport("send"))?;
        self.notifier.notify().map_err(transport("notify"))?;
        Ok(())
    }
}
