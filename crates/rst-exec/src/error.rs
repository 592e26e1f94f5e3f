//! Errors of the executive and of recorder sinks.

use rst_core::ModuleError;

/// An error a [`CycleSink`](crate::CycleSink) returns. The executive stops the run on the first
/// one, still calls [`CycleSink::finish`](crate::CycleSink::finish), and returns
/// [`ExecError::Sink`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SinkError {
    /// Writing failed.
    #[error("i/o error: {0}")]
    Io(#[from] std::io::Error),
    /// The sink cannot go on, for a reason it states.
    #[error("{message}")]
    Failed {
        /// What happened.
        message: String,
    },
    /// A sink-specific error (for example the recorder's own error type).
    #[error(transparent)]
    Other(Box<dyn std::error::Error + Send + Sync + 'static>),
}

impl SinkError {
    /// A [`SinkError::Failed`] with `message`.
    pub fn failed(message: impl Into<String>) -> Self {
        Self::Failed {
            message: message.into(),
        }
    }

    /// Wrap any error as [`SinkError::Other`].
    pub fn other(error: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self::Other(Box::new(error))
    }
}

/// Which call of a sink failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SinkPhase {
    /// [`CycleSink::start`](crate::CycleSink::start), before tick 0.
    Start,
    /// [`CycleSink::cycle`](crate::CycleSink::cycle).
    Cycle,
    /// [`CycleSink::finish`](crate::CycleSink::finish), after the last tick.
    Finish,
}

impl SinkPhase {
    /// Lowercase name for messages.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Start => "start",
            Self::Cycle => "cycle",
            Self::Finish => "finish",
        }
    }
}

impl std::fmt::Display for SinkPhase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a run stopped early or could not start. Module ids are `"<arm>/<role>"`, e.g.
/// `"left/resolver"` (roles: `kinematics`, `command`, `resolver`, `plant`); the coordinator of
/// a cooperative graph is `"coordinator"`; the sink's id is `"sink"`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExecError {
    /// The executive configuration or the arm list is invalid.
    #[error("invalid executive configuration: `{field}`: {reason}")]
    Config {
        /// The offending field, e.g. `rate_hz` or `arms[1].id`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The graph of nodes is not valid (checked before tick 0).
    #[error("invalid graph: {0}")]
    Graph(Box<crate::graph::GraphError>),
    /// A module returned an error (from `start`, `initial`, `step` or `stop`). The module's
    /// error is kept as it was returned (for example a
    /// [`ModuleError::BoundExceeded`]); see [`ExecError::module_error`].
    #[error("{id} failed at tick {tick}: {source}")]
    Module {
        /// `"<arm>/<role>"`, or `"coordinator"`.
        id: String,
        /// The tick of the failing call (`start` and `initial`: 0; `stop`: the ticks run).
        tick: u64,
        /// The module's error.
        #[source]
        source: ModuleError,
    },
    /// A module or the sink panicked; the panic was caught in its stage.
    #[error("{id} panicked at tick {tick}: {message}")]
    Panic {
        /// `"<arm>/<role>"` or `"sink"`.
        id: String,
        /// The tick of the call that panicked.
        tick: u64,
        /// The panic message.
        message: String,
    },
    /// A module output contains NaN or an infinity.
    #[error("{id} output `{field}` is not finite at tick {tick}")]
    NonFinite {
        /// `"<arm>/<role>"`.
        id: String,
        /// The tick of the step (a plant's step at tick k outputs the state at k + 1).
        tick: u64,
        /// The output field, e.g. `qd`, `twist_por_in_base`, `sensed.q`.
        field: &'static str,
    },
    /// A module output vector does not have the arm's number of joints.
    #[error(
        "{id} output `{field}` has {got} elements at tick {tick}, the arm has {expected} joints"
    )]
    Shape {
        /// `"<arm>/<role>"`.
        id: String,
        /// The tick of the step.
        tick: u64,
        /// The output field.
        field: &'static str,
        /// The arm's dof.
        expected: usize,
        /// The output's length.
        got: usize,
    },
    /// The recorder sink failed.
    #[error("sink {phase} failed at tick {tick}: {source}")]
    Sink {
        /// Which call failed.
        phase: SinkPhase,
        /// The cycle being recorded (`start`: 0; `finish`: the ticks run).
        tick: u64,
        /// The sink's error.
        #[source]
        source: SinkError,
    },
    /// The cancel flag was set (for example by a SIGINT handler); ticks `0..tick` ran.
    #[error("run cancelled before tick {tick}")]
    Cancelled {
        /// The first tick that did not run.
        tick: u64,
    },
    /// Real-time pacing with the `Abort` policy: a cycle did not finish within its period.
    #[error(
        "cycle {tick} overran its deadline: it took {exec_s:.6} s of a {period_s:.6} s period"
    )]
    Overrun {
        /// The tick of the late cycle (it completed; it is recorded).
        tick: u64,
        /// Its execution time \[s\].
        exec_s: f64,
        /// The control period \[s\].
        period_s: f64,
    },
    /// A stage received a message stamped with another tick than the one it expected
    /// (a wiring fault of the executive; it cannot happen with correct wiring).
    #[error("{id}: input `{edge}` carries tick {got}, expected tick {expected}")]
    TickMismatch {
        /// The receiving stage.
        id: String,
        /// The input edge, e.g. `arm1/resolver.task_command`.
        edge: String,
        /// The tick the stage expected.
        expected: u64,
        /// The tick of the message.
        got: u64,
    },
    /// A stage ended without a reason (an executive fault, never a module's).
    #[error("internal executive fault in {id}: {message}")]
    Internal {
        /// The stage.
        id: String,
        /// What happened.
        message: String,
    },
}

impl ExecError {
    /// The module's own error, for [`ExecError::Module`] (for example to tell a
    /// [`ModuleError::BoundExceeded`] of a coordinator from other failures).
    pub fn module_error(&self) -> Option<&ModuleError> {
        match self {
            Self::Module { source, .. } => Some(source),
            _ => None,
        }
    }

    /// The tick the error belongs to, when it has one.
    pub fn tick(&self) -> Option<u64> {
        match self {
            Self::Module { tick, .. }
            | Self::Panic { tick, .. }
            | Self::NonFinite { tick, .. }
            | Self::Shape { tick, .. }
            | Self::Sink { tick, .. }
            | Self::Cancelled { tick }
            | Self::Overrun { tick, .. } => Some(*tick),
            Self::TickMismatch { expected, .. } => Some(*expected),
            Self::Config { .. } | Self::Graph(_) | Self::Internal { .. } => None,
        }
    }
}

impl From<crate::graph::GraphError> for ExecError {
    fn from(e: crate::graph::GraphError) -> Self {
        Self::Graph(Box::new(e))
    }
}

/// The message of a caught panic payload.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&'static str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".to_string()
    }
}
