//! A `twin serve` process for `--spawn-twin`: started per scenario on the run's bus, its
//! stdin the control channel for fault injections, stopped after the scenario.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use transport::TransportError;
use transport::control::ControlSink;

use super::BusAddress;
use crate::scenario::Scenario;

/// A `twin serve` child process, stopped (SIGTERM, then SIGKILL) when dropped.
pub struct TwinProcess {
    child: Child,
}

impl TwinProcess {
    /// Starts `twin serve` on `bus` with `--seed SEED --control-stdin`, the scenario's
    /// carcass (`--carcass`, `--viscera-scale`, `--empty-cavity`) and its `twin:` values
    /// (`--set PATH=VALUE`), in its own process
    /// group so that a Ctrl-C on the terminal reaches only the harness (which then sends the
    /// E-stop the twin must still be there to see). Its output goes to the harness's
    /// stderr; its stdin is a pipe for fault injections ([`TwinProcess::take_control`]).
    pub fn spawn(
        twin: &Path,
        bus: &BusAddress,
        seed: u64,
        config: Option<&Path>,
        scenario: &Scenario,
    ) -> Result<Self, TransportError> {
        let carcass = &scenario.carcass;
        use std::os::fd::AsFd;
        use std::os::unix::process::CommandExt;
        let stdout = std::io::stderr()
            .as_fd()
            .try_clone_to_owned()
            .map_or_else(|_| Stdio::null(), Stdio::from);
        let mut cmd = Command::new(twin);
        cmd.arg("serve").args(bus.serve_args()).args([
            "--seed",
            &seed.to_string(),
            "--control-stdin",
        ]);
        if let Some(config) = config {
            cmd.arg("--config").arg(config);
        }
        // The scenario's carcass, over the config's.
        cmd.args(["--carcass", carcass.preset.name()]);
        cmd.args(["--viscera-scale", &carcass.viscera_scale.to_string()]);
        if carcass.empty {
            cmd.arg("--empty-cavity");
        }
        for (path, value) in &scenario.twin {
            cmd.arg("--set").arg(format!("{path}={value}"));
        }
        let child = cmd
            .stdin(Stdio::piped())
            .stdout(stdout)
            .process_group(0)
            .spawn()
            .map_err(|source| TransportError::Control {
                context: format!("cannot start {}", twin.display()),
                source,
            })?;
        Ok(Self { child })
    }

    /// The twin's control channel (its stdin), once.
    pub fn take_control(&mut self) -> Option<ControlSink> {
        let stdin = self.child.stdin.take()?;
        Some(ControlSink::new(Box::new(stdin)))
    }

    /// Whether it has exited already.
    pub fn exited(&mut self) -> Option<std::process::ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// SIGTERM, up to 3 s for its summary, then SIGKILL.
    pub fn stop(&mut self) {
        if self.exited().is_some() {
            return;
        }
        if let Ok(pid) = i32::try_from(self.child.id()) {
            let _ = nix::sys::signal::kill(
                nix::unistd::Pid::from_raw(pid),
                nix::sys::signal::Signal::SIGTERM,
            );
        }
        let give_up = Instant::now() + Duration::from_secs(3);
        while Instant::now() < give_up {
            if self.exited().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for TwinProcess {
    fn drop(&mut self) {
        self.stop();
    }
}
