//! The control channel of a twin on a real bus: fault injections and their ends as JSON
//! lines, the way `twin serve --control-stdin` reads them (format: [`twin::injection`]).
//! A bus with real boards has no such channel: injecting (or clearing) there is an error,
//! never a no-op.

use std::io::Write;

use twin::injection::FaultChange;

use crate::TransportError;

/// Where a bus transport sends fault changes: a spawned twin's stdin, or nowhere
/// (`ControlSink::default()`: real boards).
#[derive(Default)]
pub struct ControlSink {
    sink: Option<Box<dyn Write + Send>>,
}

impl std::fmt::Debug for ControlSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControlSink")
            .field("connected", &self.is_connected())
            .finish()
    }
}

impl ControlSink {
    /// Injections go to `sink` (e.g. the `ChildStdin` of `twin serve --control-stdin`).
    pub fn new(sink: Box<dyn Write + Send>) -> Self {
        Self { sink: Some(sink) }
    }

    /// Whether there is a twin to tell.
    pub fn is_connected(&self) -> bool {
        self.sink.is_some()
    }

    /// Sends `change` as one JSON line (one write, then a flush, so the twin sees it at
    /// once); [`TransportError::NoTwin`] without a sink. `target` names the bus in errors.
    pub fn inject(&mut self, change: &FaultChange, target: &str) -> Result<(), TransportError> {
        let Some(sink) = self.sink.as_mut() else {
            return Err(TransportError::NoTwin {
                target: target.to_string(),
            });
        };
        let mut line = twin::injection::control_line(change);
        line.push('\n');
        sink.write_all(line.as_bytes())
            .and_then(|()| sink.flush())
            .map_err(|source| TransportError::Control {
                context: format!(
                    "sending {} to the twin's control channel on {target} (has the twin exited?)",
                    line.trim_end()
                ),
                source,
            })
    }
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use super::*;

    #[derive(Clone, Default)]
    struct Shared(Arc<Mutex<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    struct Broken;

    impl Write for Broken {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::ErrorKind::BrokenPipe.into())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn without_a_sink_injection_is_an_error_that_says_what_to_do() {
        let mut c = ControlSink::default();
        assert!(!c.is_connected());
        match c.inject(&twin::Injection::TendonBreak.into(), "can0") {
            Err(e @ TransportError::NoTwin { .. }) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("fault injection on can0 needs a twin"),
                    "{msg}"
                );
                assert!(msg.contains("real boards cannot be told to fail"), "{msg}");
                assert!(msg.contains("--spawn-twin"), "{msg}");
            }
            other => panic!("expected NoTwin, got {other:?}"),
        }
    }

    #[test]
    fn with_a_sink_each_change_is_one_line_the_twin_parses() {
        let buf = Shared::default();
        let mut c = ControlSink::new(Box::new(buf.clone()));
        assert!(c.is_connected());
        let sent: [FaultChange; 3] = [
            twin::Injection::TendonBreak.into(),
            twin::Injection::TendonSlack { extra_mm: 1.25 }.into(),
            twin::injection::Clear::TendonSlack.into(),
        ];
        for i in &sent {
            c.inject(i, "vcan0").unwrap();
        }
        let text = String::from_utf8(buf.0.lock().unwrap().clone()).unwrap();
        assert!(text.ends_with('\n'), "{text:?}");
        let got: Vec<_> = text
            .lines()
            .enumerate()
            .map(|(n, l)| twin::injection::parse_control_line(n + 1, l).unwrap())
            .collect();
        assert_eq!(got, sent.map(Some));
    }

    #[test]
    fn a_closed_channel_is_an_io_error_naming_the_twin() {
        let mut c = ControlSink::new(Box::new(Broken));
        match c.inject(&twin::Injection::GearStall.into(), "vcan0") {
            Err(e @ TransportError::Control { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("\"gear_stall\""), "{msg}");
                assert!(msg.contains("control channel on vcan0"), "{msg}");
            }
            other => panic!("expected Io, got {other:?}"),
        }
    }
}
