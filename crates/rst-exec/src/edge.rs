//! Edges between stages: a forward channel of tick-stamped buffers and a return channel that
//! brings the buffers back, so that no message is allocated after start.
//!
//! An edge owns [`BUFFERS_PER_EDGE`] buffers, allocated when it is built. The sender takes a
//! free buffer from the return channel, copies its output into it and sends it forward; the
//! receiver uses it and sends it back. The forward channel is `bounded(1)`: at any time at most
//! one buffer is in it, one is held by the receiver and one by the sender, so with three buffers
//! the sender always finds one free and the return channel (bounded by the buffer count) never
//! blocks either. Every receive checks the tick stamp.
//!
//! Both channels are blocking. A stage that ends drops its edge ends; the peer's next send or
//! receive then fails with "disconnected" instead of blocking ([`Gone`]), which is how shutdown
//! propagates without any timeout. Messages already sent are still delivered first.

use crate::node::AnyMsg;
use crossbeam_channel::{bounded, Receiver, Sender};
use rst_core::Stamped;
use std::time::Duration;

/// A buffer that can be overwritten from another of the same shape without allocating.
pub(crate) trait Payload: Send + 'static {
    fn copy_payload(&mut self, src: &Self);
}

impl Payload for Box<dyn AnyMsg> {
    fn copy_payload(&mut self, src: &Self) {
        self.copy_from_any(src.as_ref());
    }
}

/// Buffers per edge (see the module doc for why three).
pub(crate) const BUFFERS_PER_EDGE: usize = 3;

/// The peer of a channel has ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Gone;

/// What a receive can yield besides a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RecvFail {
    /// The sender ended (normal shutdown, or it failed and reported its own error).
    Gone,
    /// The message carries another tick than expected.
    Tick { expected: u64, got: u64 },
}

/// Sending end of an edge.
pub(crate) struct Outlet<T> {
    fwd: Sender<Stamped<T>>,
    free: Receiver<T>,
    /// Identifies the edge (the same number in its inlet).
    pair: u64,
}

/// Receiving end of an edge.
pub(crate) struct Inlet<T> {
    /// Name of the edge for errors: the input port, e.g. `"arm1/resolver.task_command"`.
    pub(crate) name: String,
    fwd: Receiver<Stamped<T>>,
    free: Sender<T>,
    pair: u64,
}

/// An edge with [`BUFFERS_PER_EDGE`] buffers made by `make`.
pub(crate) fn edge<T: Payload>(name: String, make: impl Fn() -> T) -> (Outlet<T>, Inlet<T>) {
    static PAIRS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let pair = PAIRS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let (fwd_tx, fwd_rx) = bounded(1);
    let (free_tx, free_rx) = bounded(BUFFERS_PER_EDGE);
    for _ in 0..BUFFERS_PER_EDGE {
        free_tx
            .send(make())
            .expect("the return channel holds every buffer of its edge");
    }
    (
        Outlet {
            fwd: fwd_tx,
            free: free_rx,
            pair,
        },
        Inlet {
            name,
            fwd: fwd_rx,
            free: free_tx,
            pair,
        },
    )
}

impl<T: Payload> Outlet<T> {
    /// True when `inlet` is the other end of this edge.
    pub(crate) fn feeds(&self, inlet: &Inlet<T>) -> bool {
        self.pair == inlet.pair
    }

    /// Copy `value` into a free buffer and send it stamped with `tick` (blocks while the
    /// receiver has not taken the previous message).
    pub(crate) fn send(&self, tick: u64, value: &T) -> Result<(), Gone> {
        let mut buf = self.free.recv().map_err(|_| Gone)?;
        buf.copy_payload(value);
        self.fwd
            .send(Stamped { tick, payload: buf })
            .map_err(|_| Gone)
    }
}

impl<T> Inlet<T> {
    /// Receive the message of tick `expected` (blocks until it is sent).
    pub(crate) fn recv(&self, expected: u64) -> Result<T, RecvFail> {
        let msg = self.fwd.recv().map_err(|_| RecvFail::Gone)?;
        if msg.tick != expected {
            self.release(msg.payload);
            return Err(RecvFail::Tick {
                expected,
                got: msg.tick,
            });
        }
        Ok(msg.payload)
    }

    /// Give a buffer back to the sender. Never blocks; after the sender ended the buffer is
    /// simply dropped.
    pub(crate) fn release(&self, buf: T) {
        let _ = self.free.send(buf);
    }
}

/// A plain bounded(1) channel of small `Copy` messages (ticks, statuses, completions).
pub(crate) fn signal<T>() -> (Sender<Stamped<T>>, Receiver<Stamped<T>>) {
    bounded(1)
}

/// Receive a signal of tick `expected`.
pub(crate) fn recv_signal<T>(rx: &Receiver<Stamped<T>>, expected: u64) -> Result<T, RecvFail> {
    let msg = rx.recv().map_err(|_| RecvFail::Gone)?;
    if msg.tick != expected {
        return Err(RecvFail::Tick {
            expected,
            got: msg.tick,
        });
    }
    Ok(msg.payload)
}

/// How long one warm-up wait lasts (see [`Warmup`]).
const WARMUP_WAIT: Duration = Duration::from_millis(5);
/// Attempts per warm-up when an allocation probe can tell whether an attempt took effect.
const WARMUP_TRIES: usize = 200;

/// Pre-touches the lazily allocated parts of crossbeam's blocking path before the run, so that
/// the first time a thread really blocks on a channel during the run allocates nothing.
///
/// crossbeam allocates in two places on a blocking wait: the per-thread wait context (once per
/// thread) and the channel side's list of waiting threads (a `Vec` that grows on its first
/// registration and keeps its capacity; with one thread per side it never grows again). A wait
/// with a timeout on an empty channel (to receive) or a full one (to send) goes through the same
/// registration, unless the thread was descheduled for longer than the wait before it got to
/// register. So each warm-up is an attempt; with an allocation probe
/// ([`ExecConfig::alloc_probe`](crate::ExecConfig::alloc_probe)) the attempt is repeated until
/// the probe shows the registration's allocation (which only a registration makes), so tests
/// get a certain result; without one a single attempt is made, and a side that stayed cold
/// allocates once, the first time it blocks. The waits exist only in this setup step, never on
/// the control path, and affect no result.
#[derive(Clone, Copy)]
pub(crate) struct Warmup {
    pub(crate) probe: Option<fn() -> u64>,
}

impl Warmup {
    fn attempt(&self, mut f: impl FnMut()) {
        match self.probe {
            None => f(),
            Some(p) => {
                for _ in 0..WARMUP_TRIES {
                    let before = p();
                    f();
                    if p() > before {
                        break;
                    }
                }
            }
        }
    }

    /// Warm the calling thread's wait context (a wait on a private channel that times out).
    pub(crate) fn thread(&self) {
        let (_tx, rx) = bounded::<()>(1);
        self.attempt(|| {
            let _ = rx.recv_timeout(WARMUP_WAIT);
        });
    }

    /// Warm both sides of an empty channel: a receive that times out, then (channel filled) a
    /// send that times out; the channel is left empty. `dummy` makes messages for the filling.
    pub(crate) fn channel<T>(&self, tx: &Sender<T>, rx: &Receiver<T>, dummy: impl Fn() -> T) {
        self.attempt(|| {
            let _ = rx.recv_timeout(WARMUP_WAIT);
        });
        while tx.try_send(dummy()).is_ok() {}
        self.attempt(|| {
            let _ = tx.send_timeout(dummy(), WARMUP_WAIT);
        });
        while rx.try_recv().is_ok() {}
    }

    /// Warm the forward channel of an edge (both ends given), leaving every buffer free.
    pub(crate) fn edge<T: Payload>(&self, outlet: &Outlet<T>, inlet: &Inlet<T>) {
        self.attempt(|| {
            let _ = inlet.fwd.recv_timeout(WARMUP_WAIT);
        });
        // Fill the forward channel with one of the edge's own buffers, wait on the full channel
        // with a second one, then put both back.
        let (Ok(a), Ok(b)) = (outlet.free.try_recv(), outlet.free.try_recv()) else {
            return;
        };
        if let Err(e) = outlet.fwd.try_send(Stamped {
            tick: 0,
            payload: a,
        }) {
            let _ = inlet.free.send(e.into_inner().payload);
        }
        let mut spare = Some(b);
        self.attempt(|| {
            if let Some(b) = spare.take() {
                let msg = Stamped {
                    tick: 0,
                    payload: b,
                };
                match outlet.fwd.send_timeout(msg, WARMUP_WAIT) {
                    Ok(()) => {}
                    Err(e) => spare = Some(e.into_inner().payload),
                }
            }
        });
        while let Ok(m) = inlet.fwd.try_recv() {
            let _ = inlet.free.send(m.payload);
        }
        if let Some(b) = spare {
            let _ = inlet.free.send(b);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node::buffer;
    use rst_core::JointState;

    fn js(n: usize) -> Box<dyn AnyMsg> {
        buffer(JointState::zeros(n))
    }

    fn q0(b: &dyn AnyMsg) -> f64 {
        b.as_any().downcast_ref::<JointState>().unwrap().q[0]
    }

    #[test]
    fn receive_checks_the_tick() {
        let (tx, rx) = edge("state".into(), || js(2));
        tx.send(0, &js(2)).unwrap();
        assert!(rx.recv(0).is_ok());
        tx.send(5, &js(2)).unwrap();
        assert_eq!(
            rx.recv(1).err(),
            Some(RecvFail::Tick {
                expected: 1,
                got: 5
            })
        );
    }

    #[test]
    fn buffers_circulate_and_values_arrive() {
        let (tx, rx) = edge("state".into(), || js(2));
        for k in 0..10u64 {
            let mut s = JointState::zeros(2);
            s.q[0] = k as f64;
            tx.send(k, &buffer(s)).unwrap();
            let got = rx.recv(k).unwrap();
            assert_eq!(q0(got.as_ref()), k as f64);
            rx.release(got);
        }
    }

    #[test]
    fn dropping_a_peer_releases_the_other_side() {
        let (tx, rx) = edge("state".into(), || js(1));
        drop(rx);
        assert_eq!(tx.send(0, &js(1)), Err(Gone));
        let (tx, rx) = edge("state".into(), || js(1));
        drop(tx);
        assert_eq!(rx.recv(0).err(), Some(RecvFail::Gone));
        // a message sent before the drop is still delivered
        let (tx, rx) = edge("state".into(), || js(1));
        tx.send(0, &js(1)).unwrap();
        drop(tx);
        assert!(rx.recv(0).is_ok());
        assert_eq!(rx.recv(1).err(), Some(RecvFail::Gone));
    }

    #[test]
    fn warm_up_leaves_edges_empty_with_all_buffers_free() {
        for probe in [None, Some(probe_ticking as fn() -> u64)] {
            let w = Warmup { probe };
            let (tx, rx) = edge("state".into(), || js(1));
            w.edge(&tx, &rx);
            assert!(rx.fwd.is_empty());
            assert_eq!(tx.free.len(), BUFFERS_PER_EDGE);
            let (stx, srx) = signal::<()>();
            w.channel(&stx, &srx, || Stamped {
                tick: 0,
                payload: (),
            });
            assert!(srx.is_empty());
        }
    }

    /// A probe that sees an allocation at every call: one attempt per warm-up.
    fn probe_ticking() -> u64 {
        static N: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        N.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    }
}
