//! Fault injection for tests of the failure paths (`--inject-fault KIND@N`, hidden): a
//! resolver that fails at one tick, and an output that fails after some bytes.

use super::sink::WriteSeek;
use crate::error::UsageError;
use rst_core::{Diagnostics, JointCommand, Module, ModuleError, Resolver, ResolverInput, Tick};
use std::io::{Seek, Write};

/// A fault to inject into a run (`--inject-fault`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// `error@TICK`: the first arm's resolver returns an error at tick `TICK`.
    Error(u64),
    /// `panic@TICK`: the first arm's resolver panics at tick `TICK`.
    Panic(u64),
    /// `nan@TICK`: the first arm's resolver outputs a NaN joint rate at tick `TICK`.
    Nan(u64),
    /// `write@BYTES`: the output file fails once `BYTES` bytes have been written.
    Write(u64),
}

impl Fault {
    /// Parse `KIND@N` (`error@3`, `panic@3`, `nan@3`, `write@4096`); a mistake is a
    /// [`UsageError`].
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        let (kind, n) = text
            .split_once('@')
            .ok_or_else(|| UsageError(format!("--inject-fault `{text}`: expected KIND@N")))?;
        let n: u64 = n.parse().map_err(|_| {
            UsageError(format!(
                "--inject-fault `{text}`: `{n}` is not a whole number"
            ))
        })?;
        Ok(match kind {
            "error" => Self::Error(n),
            "panic" => Self::Panic(n),
            "nan" => Self::Nan(n),
            "write" => Self::Write(n),
            _ => {
                return Err(UsageError(format!(
                    "--inject-fault `{text}`: kind must be error, panic, nan or write"
                ))
                .into())
            }
        })
    }

    /// The first arm's resolver with this fault, or the resolver itself for a write fault.
    pub(crate) fn wrap_resolver(self, inner: Box<dyn Resolver>) -> Box<dyn Resolver> {
        match self {
            Self::Write(_) => inner,
            fault => Box::new(FaultyResolver { inner, fault }),
        }
    }
}

/// The output writer with a write fault, or the writer itself without one.
pub(crate) fn writer<W: Write + Seek + Send + 'static>(
    fault: Option<Fault>,
    inner: W,
) -> Box<dyn WriteSeek> {
    match fault {
        Some(Fault::Write(limit)) => Box::new(FailAfter {
            inner,
            limit,
            written: 0,
        }),
        _ => Box::new(inner),
    }
}

/// A resolver that fails on purpose at one tick.
struct FaultyResolver {
    inner: Box<dyn Resolver>,
    fault: Fault,
}

impl Module for FaultyResolver {
    fn kind(&self) -> &'static str {
        self.inner.kind()
    }
    fn start(&mut self, tick: &Tick) -> Result<(), ModuleError> {
        self.inner.start(tick)
    }
    fn stop(&mut self) -> Result<(), ModuleError> {
        self.inner.stop()
    }
}

impl Resolver for FaultyResolver {
    fn step(
        &mut self,
        tick: &Tick,
        input: &ResolverInput<'_>,
        out: &mut JointCommand,
    ) -> Result<(), ModuleError> {
        self.inner.step(tick, input, out)?;
        match self.fault {
            Fault::Error(t) if t == tick.index => Err(ModuleError::Failed {
                kind: "fault",
                message: format!("injected error at tick {t}"),
            }),
            Fault::Panic(t) if t == tick.index => panic!("injected panic at tick {t}"),
            Fault::Nan(t) if t == tick.index => {
                out.qd[0] = f64::NAN;
                Ok(())
            }
            _ => Ok(()),
        }
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.inner.set_diagnostics(diagnostics);
    }
}

/// A writer that fails once `limit` bytes have been written (`write@BYTES`).
struct FailAfter<W> {
    inner: W,
    limit: u64,
    written: u64,
}

impl<W: Write> Write for FailAfter<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.written >= self.limit {
            return Err(std::io::Error::other("injected write failure"));
        }
        let n = buf.len().min((self.limit - self.written) as usize);
        let n = self.inner.write(&buf[..n])?;
        self.written += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl<W: Seek> Seek for FailAfter<W> {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_by_kind_and_bad_text_is_a_usage_error() {
        assert_eq!(Fault::parse("error@3").unwrap(), Fault::Error(3));
        assert_eq!(Fault::parse("panic@0").unwrap(), Fault::Panic(0));
        assert_eq!(Fault::parse("nan@7").unwrap(), Fault::Nan(7));
        assert_eq!(Fault::parse("write@4096").unwrap(), Fault::Write(4096));
        for bad in ["error", "error@x", "boom@3", "nan@-1"] {
            let e = Fault::parse(bad).unwrap_err();
            assert!(e.is::<UsageError>(), "{bad}: {e}");
        }
    }

    #[test]
    fn a_failing_writer_stops_at_its_limit() {
        let mut w = FailAfter {
            inner: std::io::Cursor::new(Vec::new()),
            limit: 5,
            written: 0,
        };
        assert_eq!(w.write(b"abc").unwrap(), 3);
        assert_eq!(w.write(b"defg").unwrap(), 2);
        assert!(w.write(b"h").is_err());
        assert_eq!(w.inner.into_inner(), b"abcde");
    }
}
