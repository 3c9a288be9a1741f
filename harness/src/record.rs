//! The runner's recorder: every frame, the measured pose and the verdicts into the
//! scenario's MCAP, candump log and plot (the `recorder` crate).

use std::path::Path;

use recorder::{Pose, Recording, RecordingFiles, RecordingMeta, Verdict};
use transport::{Direction, TimedFrame};
use twin::model::HandGeometry;
use twin::time::TimeNs;

use crate::observe::Observed;
use crate::runner::Sink;
use crate::suite::Job;

/// A [`Sink`] that records. Errors while recording are kept, not fatal to the run: the
/// run's verdict must not depend on the disk, but the report says the recording failed.
pub struct Recorder {
    rec: Recording,
    geometry: HandGeometry,
    error: Option<recorder::RecordError>,
}

impl Recorder {
    /// Creates `<dir>/<scenario>.{mcap,candump.log,svg}`.
    pub fn create(
        dir: &Path,
        job: &Job,
        seed: u64,
        target: &str,
        iface: &str,
    ) -> Result<Self, recorder::RecordError> {
        let meta = RecordingMeta {
            scenario_name: job.scenario.name.clone(),
            scenario_path: job.path.display().to_string(),
            scenario_yaml: job.scenario.text.clone(),
            seed,
            target: target.to_string(),
            harness_version: env!("CARGO_PKG_VERSION").to_string(),
            iface: iface.to_string(),
        };
        Ok(Self {
            rec: Recording::create(dir, &meta)?,
            geometry: crate::kin::default_geometry(),
            error: None,
        })
    }

    fn keep(&mut self, r: Result<(), recorder::RecordError>) {
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }

    /// Writes the index, summary and plot.
    pub fn finish(self) -> Result<RecordingFiles, recorder::RecordError> {
        let files = self.rec.finish()?;
        match self.error {
            Some(e) => Err(e),
            None => Ok(files),
        }
    }
}

impl Sink for Recorder {
    fn frame(&mut self, f: &TimedFrame) {
        let r = self.rec.frame(f.at.0, f.dir == Direction::Tx, &f.frame);
        self.keep(r);
    }

    fn sample(&mut self, t: TimeNs, m: &Observed) {
        let pts = self
            .geometry
            .kinematics()
            .chain_points_hand_mm(&m.theta_deg);
        let pose = Pose {
            t_ns: t.0,
            theta_deg: m.theta_deg,
            stroke_mm: m.servo.position,
            depth_mm: m.stage.position,
            gear_deg: m.gear.position,
            knuckles_mm: pts.map(|f| f.map(|p| [p.x, p.y, p.z])),
        };
        let r = self.rec.pose(&pose);
        self.keep(r);
    }

    fn verdict(&mut self, t: TimeNs, check: &str, passed: bool, message: &str) {
        let r = self.rec.verdict(&Verdict {
            t_ns: t.0,
            check: check.to_string(),
            passed,
            message: message.to_string(),
        });
        self.keep(r);
    }
}
