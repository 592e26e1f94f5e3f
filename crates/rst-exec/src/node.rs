//! Nodes of the graph: a module instance with typed input and output ports.
//!
//! A [`Node`] declares its ports once, when the graph is built ([`Node::ports`]); the executive
//! checks every edge against them and then hands the node its inputs and outputs each tick as
//! type-erased buffers ([`Inputs`], [`Outputs`]) that the node reads and writes by type. The
//! buffers are made by the producing node ([`Node::make_output`], sized by the arm) before tick
//! 0 and reused: a tick allocates nothing.
//!
//! The role traits of `rst-core` become nodes through the adapters in `arm.rs`
//! ([`KinematicsNode`](crate::KinematicsNode) and the others) and in `coordinated.rs`
//! ([`CoordinatorNode`](crate::CoordinatorNode), a `Coordinator` of several arms); a node
//! that does not fit a role implements [`Node`] itself.

use crate::check::Bad;
use rst_core::{Diagnostics, Message, ModuleError, Tick};
use std::any::{Any, TypeId};

/// The type of a port's messages: a Rust type implementing [`Message`].
#[derive(Clone, Copy, Debug)]
pub struct MsgType {
    id: TypeId,
    name: &'static str,
}

impl MsgType {
    /// The port type of messages of type `T`.
    pub fn of<T: Message>() -> Self {
        Self {
            id: TypeId::of::<T>(),
            name: short_type_name(std::any::type_name::<T>()),
        }
    }

    /// The type's name without its module path, e.g. `PlantOutput`.
    pub fn name(&self) -> &'static str {
        self.name
    }
}

impl PartialEq for MsgType {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id
    }
}

impl Eq for MsgType {}

fn short_type_name(full: &'static str) -> &'static str {
    // `rst_core::messages::PlantOutput` -> `PlantOutput` (no generics in message types)
    full.rsplit("::").next().unwrap_or(full)
}

/// One declared port of a node.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PortDecl {
    /// Name, unique among the node's inputs (or outputs), e.g. `"state"`.
    pub name: String,
    /// Message type.
    pub ty: MsgType,
    /// Outputs only: the node gives this port an initial value ([`Node::initial`]), so it may
    /// feed a delayed (feedback) edge, whose consumer reads that value at tick 0.
    pub initial: bool,
    /// Outputs only: the port may have no consumer (a diagnostic output nobody reads).
    pub optional: bool,
}

impl PortDecl {
    /// A port `name` of message type `T`.
    pub fn new<T: Message>(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            ty: MsgType::of::<T>(),
            initial: false,
            optional: false,
        }
    }

    /// An output that has an initial value (see [`PortDecl::initial`]).
    pub fn with_initial(mut self) -> Self {
        self.initial = true;
        self
    }

    /// An output that may have no consumer.
    pub fn optional(mut self) -> Self {
        self.optional = true;
        self
    }
}

/// The ports of a node, in the order its [`Inputs`] and [`Outputs`] index them.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Ports {
    /// Input ports.
    pub inputs: Vec<PortDecl>,
    /// Output ports.
    pub outputs: Vec<PortDecl>,
}

/// A type-erased message buffer.
pub trait AnyMsg: Send {
    /// The buffer as `Any`, to downcast.
    fn as_any(&self) -> &dyn Any;
    /// The buffer as `Any`, to downcast mutably.
    fn as_any_mut(&mut self) -> &mut dyn Any;
    /// Copy `other` (of the same type and shape) into `self` without allocating.
    fn copy_from_any(&mut self, other: &dyn AnyMsg);
    /// A new buffer with the same content (allocates: for building edges before tick 0).
    fn clone_box(&self) -> Box<dyn AnyMsg>;
}

impl<T: Message + Clone> AnyMsg for T {
    fn as_any(&self) -> &dyn Any {
        self
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }

    fn copy_from_any(&mut self, other: &dyn AnyMsg) {
        let other = other
            .as_any()
            .downcast_ref::<T>()
            .expect("edges connect ports of one type (checked when the graph is built)");
        self.copy_from_msg(other);
    }

    fn clone_box(&self) -> Box<dyn AnyMsg> {
        Box::new(self.clone())
    }
}

/// A boxed message buffer of type `T`.
pub fn buffer<T: Message + Clone>(value: T) -> Box<dyn AnyMsg> {
    Box::new(value)
}

/// A tapped buffer as its message type (checked when the graph was built).
pub(crate) fn downcast<T: Message>(b: &dyn AnyMsg) -> &T {
    b.as_any()
        .downcast_ref::<T>()
        .expect("tap types are checked when the graph is built")
}

/// Where one input of a node reads from in the single-threaded driver.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Source {
    /// An output of an earlier node in the tick's order, this tick's value.
    Current { node: usize, port: usize },
    /// An output's value of the previous tick (or its initial value at tick 0).
    Delayed { node: usize, port: usize },
}

/// The inputs of one step, by the index of the node's input ports.
pub struct Inputs<'a>(InputsRepr<'a>);

enum InputsRepr<'a> {
    /// Resolved through the graph's output buffers (single-threaded driver).
    Graph {
        sources: &'a [Source],
        current: &'a [Vec<Box<dyn AnyMsg>>],
        delayed: &'a [Vec<Option<Box<dyn AnyMsg>>>],
    },
    /// Buffers received over the node's edges (threaded driver).
    Received(&'a [Box<dyn AnyMsg>]),
}

impl<'a> Inputs<'a> {
    pub(crate) fn graph(
        sources: &'a [Source],
        current: &'a [Vec<Box<dyn AnyMsg>>],
        delayed: &'a [Vec<Option<Box<dyn AnyMsg>>>],
    ) -> Self {
        Self(InputsRepr::Graph {
            sources,
            current,
            delayed,
        })
    }

    pub(crate) fn received(buffers: &'a [Box<dyn AnyMsg>]) -> Self {
        Self(InputsRepr::Received(buffers))
    }

    fn raw(&self, i: usize) -> &'a dyn AnyMsg {
        match &self.0 {
            InputsRepr::Graph {
                sources,
                current,
                delayed,
            } => match sources[i] {
                Source::Current { node, port } => current[node][port].as_ref(),
                Source::Delayed { node, port } => delayed[node][port]
                    .as_deref()
                    .expect("every delayed output has a buffer (made when the graph is built)"),
            },
            InputsRepr::Received(b) => b[i].as_ref(),
        }
    }

    /// Input `i` as a `T`. Panics if the port was declared with another type (the graph's
    /// check makes that a build error, not a run-time one).
    pub fn get<T: Message>(&self, i: usize) -> &'a T {
        self.raw(i)
            .as_any()
            .downcast_ref::<T>()
            .expect("input types are checked when the graph is built")
    }
}

/// The outputs of one step, by the index of the node's output ports.
pub struct Outputs<'a>(&'a mut [Box<dyn AnyMsg>]);

impl<'a> Outputs<'a> {
    pub(crate) fn new(buffers: &'a mut [Box<dyn AnyMsg>]) -> Self {
        Self(buffers)
    }

    /// Output `i` as a `T`, to write in place.
    pub fn get_mut<T: Message>(&mut self, i: usize) -> &mut T {
        self.0[i]
            .as_any_mut()
            .downcast_mut::<T>()
            .expect("output types are checked when the graph is built")
    }

    /// Output `i` as a `T`, to read.
    pub fn get<T: Message>(&self, i: usize) -> &T {
        self.0[i]
            .as_any()
            .downcast_ref::<T>()
            .expect("output types are checked when the graph is built")
    }

    /// The outputs `0..mid` and `mid..` apart, to write two of them at once (output `mid + i`
    /// is output `i` of the second part).
    pub fn split_at_mut(&mut self, mid: usize) -> (Outputs<'_>, Outputs<'_>) {
        let (first, second) = self.0.split_at_mut(mid);
        (Outputs(first), Outputs(second))
    }
}

/// What is wrong with a node's output after a step (see [`Node::check`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BadOutput(pub(crate) Bad);

impl BadOutput {
    /// A non-finite value in field `field`.
    pub fn non_finite(field: &'static str) -> Self {
        Self(Bad::NonFinite(field))
    }

    /// A vector `field` of length `got` where `expected` was due.
    pub fn shape(field: &'static str, expected: usize, got: usize) -> Self {
        Self(Bad::Shape {
            field,
            expected,
            got,
        })
    }
}

/// A module instance in the graph.
///
/// Lifecycle: [`ports`](Node::ports) and [`make_output`](Node::make_output) when the graph is
/// built; [`start`](Node::start); [`initial`](Node::initial) for the outputs that feed delayed
/// edges; then [`step`](Node::step) once per tick with every input of that tick; [`stop`](Node::stop)
/// at the end, also after a failure elsewhere.
pub trait Node: Send {
    /// Stable kind name of the module inside, e.g. `"whitney"`.
    fn kind(&self) -> &'static str;

    /// The node's input and output ports (called once, when the graph is built).
    fn ports(&self) -> Ports;

    /// A buffer for output `port`, sized for the arm (called when the graph is built).
    fn make_output(&self, port: usize) -> Box<dyn AnyMsg>;

    /// Called once before tick 0.
    fn start(&mut self, _tick: &Tick) -> Result<(), ModuleError> {
        Ok(())
    }

    /// Write the initial value of every output declared [`PortDecl::with_initial`] (what the
    /// consumers of its delayed edges read at tick 0).
    fn initial(&mut self, _outputs: &mut Outputs<'_>) -> Result<(), ModuleError> {
        Ok(())
    }

    /// One tick: read `inputs`, write every output.
    fn step(
        &mut self,
        tick: &Tick,
        inputs: &Inputs<'_>,
        outputs: &mut Outputs<'_>,
    ) -> Result<(), ModuleError>;

    /// Check the outputs just written (shape and finiteness); a failure stops the run with
    /// `ExecError::NonFinite` or `ExecError::Shape` naming this node.
    fn check(&self, _outputs: &Outputs<'_>) -> Result<(), BadOutput> {
        Ok(())
    }

    /// Which diagnostics must be exact (called before `start`: `Exact` when a sink records the
    /// run). A node without diagnostics ignores it.
    fn set_diagnostics(&mut self, _diagnostics: Diagnostics) {}

    /// Called once at the end of a run, also after a failure of another node.
    fn stop(&mut self) -> Result<(), ModuleError> {
        Ok(())
    }
}
