//! The runner's recorder: every frame, the measured pose and the verdicts into the
//! scenario's MCAP, candump log and plot (the `recorder` crate), written on a thread of
//! its own beside the run, and to the live view while one is served (`crate::live`).

use std::path::Path;

use hil_time::TimeNs;
use recorder::{
    BackgroundRecording, Contact, GraspPose, Pose, RecordingFiles, RecordingMeta, RunEnd, Subject,
    Verdict,
};
use transport::{Direction, TimedFrame};
use twin::model::HandGeometry;

use crate::observe::{GraspObserved, Observed};
use crate::runner::{Judged, ScenarioReport, Sink};
use crate::suite::Job;

/// A [`Sink`] that records. Errors while recording are kept, not fatal to the run: the
/// run's verdict must not depend on the disk, but [`Recorder::finish`] reports them.
pub struct Recorder {
    rec: BackgroundRecording,
    geometry: HandGeometry,
    /// When the last verdict was given: the end of the run, once it has ended.
    last_verdict_ns: u64,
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
            rec: BackgroundRecording::create_tapped(dir, &meta, crate::live::tap())?,
            geometry: crate::kin::default_geometry(),
            last_verdict_ns: 0,
        })
    }

    /// Waits for the writer: index, summary and plot written; the first error met. `run`
    /// is the run's report when it reached its end (its final verdicts recorded): then the
    /// end-of-run record goes in first; without it the recording reads back incomplete.
    pub fn finish(
        mut self,
        run: Option<&ScenarioReport>,
    ) -> Result<RecordingFiles, recorder::RecordError> {
        if let Some(report) = run {
            self.rec.end_run(RunEnd {
                t_ns: self.last_verdict_ns,
                outcome: report.outcome.label().trim_end().to_string(),
                aborted: report.aborted.clone(),
            });
        }
        self.rec.finish()
    }
}

impl Recorder {
    /// Records a verdict that is no check of the runner's (`harness conform`'s per signal).
    pub fn verdict_on(&mut self, t: TimeNs, subject: String, passed: bool, message: String) {
        self.last_verdict_ns = t.0;
        self.rec.verdict(Verdict {
            t_ns: t.0,
            subject: Subject::Check(subject),
            passed,
            message,
        });
    }

    /// Finishes a recording that is no scenario run (`harness conform`): its end-of-run
    /// record says `outcome`.
    ///
    /// # Errors
    /// As [`Recorder::finish`].
    pub fn finish_as(mut self, outcome: &str) -> Result<RecordingFiles, recorder::RecordError> {
        self.rec.end_run(RunEnd {
            t_ns: self.last_verdict_ns,
            outcome: outcome.to_owned(),
            aborted: None,
        });
        self.rec.finish()
    }
}

impl Sink for Recorder {
    fn frame(&mut self, f: &TimedFrame) {
        self.rec.frame(f.at.0, f.dir == Direction::Tx, &f.frame);
    }

    fn predicted(&mut self, f: &TimedFrame) {
        self.rec.predicted(f.at.0, &f.frame);
    }

    fn sample(&mut self, t: TimeNs, m: &Observed) {
        let knuckles_mm = self
            .geometry
            .kinematics()
            .chain_points_hand_array_mm(&m.theta_deg);
        let pose = Pose {
            t_ns: t.0,
            theta_deg: m.theta_deg,
            stroke_mm: m.servo.position,
            depth_mm: m.stage.position,
            gear_deg: m.gear.position,
            knuckles_mm,
            grasp: grasp_pose(&m.grasp),
        };
        self.rec.pose(&pose);
    }

    fn verdict(&mut self, t: TimeNs, judged: Judged<'_>) {
        self.last_verdict_ns = t.0;
        let (subject, failure) = match judged {
            Judged::Step(s) => (
                Subject::Step {
                    index: s.index,
                    kind: s.kind.to_string(),
                },
                s.failure.clone(),
            ),
            Judged::Check(c) => (
                Subject::Check(c.check.name().to_string()),
                c.first.as_ref().map(ToString::to_string),
            ),
        };
        self.rec.verdict(Verdict {
            t_ns: t.0,
            subject,
            passed: failure.is_none(),
            message: failure.unwrap_or_else(|| "ok".to_string()),
        });
    }
}

/// The grasp for the recording, when it is known (the twin's ground truth): on real boards
/// nothing grasp-related is recorded.
fn grasp_pose(g: &GraspObserved) -> Option<GraspPose> {
    g.known.then(|| GraspPose {
        viscera_depth_mm: g.viscera_depth_mm,
        held: g.held,
        grip_n: g.grip_n,
        contact_n: g.contact_n,
        slip_mm: g.slip_mm,
        contacts: g
            .arrows
            .map(|finger| finger.map(|(point_mm, force_n)| Contact { point_mm, force_n })),
    })
}
