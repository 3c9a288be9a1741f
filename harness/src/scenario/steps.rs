//! The step model the runner plays: what each step does ([`StepKind`], with its grasp target
//! or injected fault), the validated [`Step`] and [`Scenario`], the failure a negative scenario
//! must produce, and the step kinds as written in files.
//!
//! Durations are [`DurationNs`], integer nanoseconds.

use hil_time::DurationNs;

use super::params::{Checks, Conformance};
use super::raw::CheckName;
use super::vocab::{BoardId, CarcassPreset, FaultCode, Signal, SignalCondition};

/// Default whole-run deadline, seconds.
pub const DEFAULT_TIMEOUT_S: f64 = 30.0;

/// How far a grasp reels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GraspTarget {
    /// To a tendon stroke, mm.
    Stroke {
        /// Target stroke, mm.
        stroke_mm: f64,
    },
    /// Until a condition holds (`Below` or `Above` only).
    Until(SignalCondition),
}

/// A fault a step injects: one the twin shows (in-process, or through a spawned twin's
/// control channel), or the harness's own.
#[derive(Debug, Clone, PartialEq)]
pub enum Fault {
    /// A fault of the twin, as the twin defines it.
    Twin(twin::Injection),
    /// The harness stops its own heartbeat.
    HeartbeatStop,
}

/// A fault a `clear_fault` step ends: one the twin shows, or the harness's own.
#[derive(Debug, Clone, PartialEq)]
pub enum FaultClear {
    /// The end of a fault of the twin, as the twin defines it.
    Twin(twin::injection::Clear),
    /// The harness's heartbeat resumes.
    HeartbeatStop,
}

/// What a step does.
#[derive(Debug, Clone, PartialEq)]
pub enum StepKind {
    /// Enable drives.
    Enable {
        /// Tendon servo.
        servo: bool,
        /// Rotation motor.
        gear: bool,
        /// Stage.
        stage: bool,
        /// Deadline for the boards to report enabled.
        within: DurationNs,
    },
    /// Stage in to a depth.
    Insert {
        /// Depth, mm.
        depth_mm: f64,
        /// Speed, mm/s.
        speed_mm_s: f64,
        /// Deadline for the motion to finish; `None` (`no_wait`): start it and go on.
        within: Option<DurationNs>,
    },
    /// Side fingers to theta1 (left +, right −).
    Rotate {
        /// Target theta1, degrees.
        theta1_deg: f64,
        /// Speed, degrees/s.
        speed_deg_s: f64,
        /// Deadline for the motion to finish; `None` (`no_wait`): start it and go on.
        within: Option<DurationNs>,
    },
    /// Reel the tendon in.
    Grasp {
        /// How far.
        target: GraspTarget,
        /// Speed, mm/s.
        speed_mm_s: f64,
        /// Deadline for the motion to finish; `None` (`no_wait`): start it and go on.
        within: Option<DurationNs>,
    },
    /// Let the tendon out, to rest or part of the way.
    Release {
        /// Stroke to stop at, mm (0: the rest posture).
        to_stroke_mm: f64,
        /// Speed, mm/s.
        speed_mm_s: f64,
        /// Deadline for the motion to finish; `None` (`no_wait`): start it and go on.
        within: Option<DurationNs>,
    },
    /// Stage back out.
    Retract {
        /// Target depth, mm.
        depth_mm: f64,
        /// Speed, mm/s.
        speed_mm_s: f64,
        /// Deadline for the motion to finish; `None` (`no_wait`): start it and go on.
        within: Option<DurationNs>,
    },
    /// A signal must satisfy a condition before the deadline.
    Expect {
        /// Signal and condition.
        expect: SignalCondition,
        /// Deadline.
        within: DurationNs,
    },
    /// A signal must satisfy a condition throughout.
    Hold {
        /// Signal and condition.
        hold: SignalCondition,
        /// Duration.
        duration: DurationNs,
    },
    /// Do nothing.
    Wait {
        /// Duration.
        duration: DurationNs,
    },
    /// Emergency stop.
    EStop,
    /// Inject a fault (twin only).
    Inject {
        /// The fault.
        fault: Fault,
    },
    /// A board must report a fault before the deadline.
    ExpectFault {
        /// Board.
        board: BoardId,
        /// Code.
        code: FaultCode,
        /// Deadline.
        within: DurationNs,
    },
    /// End a fault an earlier step injected.
    ClearFault {
        /// What ends.
        fault: FaultClear,
    },
}

impl StepKind {
    /// The step's key in scenario files.
    pub const fn name(&self) -> &'static str {
        match self {
            StepKind::Enable { .. } => "enable",
            StepKind::Insert { .. } => "insert",
            StepKind::Rotate { .. } => "rotate",
            StepKind::Grasp { .. } => "grasp",
            StepKind::Release { .. } => "release",
            StepKind::Retract { .. } => "retract",
            StepKind::Expect { .. } => "expect",
            StepKind::Hold { .. } => "hold",
            StepKind::Wait { .. } => "wait",
            StepKind::EStop => "estop",
            StepKind::Inject { .. } => "inject",
            StepKind::ExpectFault { .. } => "expect_fault",
            StepKind::ClearFault { .. } => "clear_fault",
        }
    }

    /// The step's deadline or duration, if it has one.
    pub const fn duration(&self) -> Option<DurationNs> {
        match *self {
            StepKind::Insert { within, .. }
            | StepKind::Rotate { within, .. }
            | StepKind::Grasp { within, .. }
            | StepKind::Release { within, .. }
            | StepKind::Retract { within, .. } => within,
            StepKind::Enable { within, .. }
            | StepKind::Expect { within, .. }
            | StepKind::ExpectFault { within, .. } => Some(within),
            StepKind::Hold { duration, .. } | StepKind::Wait { duration } => Some(duration),
            StepKind::EStop | StepKind::Inject { .. } | StepKind::ClearFault { .. } => None,
        }
    }
}

/// One validated step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Index in `steps` (0-based, as in key paths `steps[3]`).
    pub index: usize,
    /// Line of the step in its file (1-based), for reports.
    pub line: u64,
    /// Its `name:`, if it has one.
    pub name: Option<String>,
    /// Where it sits, for reports: its name and the `repeat` iterations around it, e.g.
    /// `"pull out", cycle 3/5`; empty for a plain step.
    pub label: String,
    /// What it does.
    pub kind: StepKind,
    /// Checks in force during this step: the whole-run checks with the step's overrides.
    pub checks: Checks,
}

/// The failure a negative scenario must produce.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExpectedFailure {
    /// The checks that must all fail (at least one).
    pub checks: Vec<CheckName>,
    /// The signal the violation must name, if given (one check only).
    pub signal: Option<Signal>,
    /// The name of the step during which each check must fail first, if given.
    pub step: Option<String>,
}

impl ExpectedFailure {
    /// The checks' names, as written: `grip` or `grip + interference`.
    pub fn names(&self) -> String {
        let names: Vec<&str> = self.checks.iter().map(|c| c.name()).collect();
        names.join(" + ")
    }
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// What it proves.
    pub description: String,
    /// The file it was loaded from (or the name given to `load_str`).
    pub source: String,
    /// The YAML text it was loaded from (recorded with every run).
    pub text: String,
    /// The carcass the twin models.
    pub carcass: Carcass,
    /// The twin's parameters this scenario sets (`twin:`), by dotted path, in file order.
    pub twin: Vec<(String, twin::model::ConfigValue)>,
    /// Twin seed, if the file fixes one.
    pub seed: Option<u64>,
    /// Whole-run deadline.
    pub timeout: DurationNs,
    /// Whole-run checks.
    pub checks: Checks,
    /// Steps, in order (never empty).
    pub steps: Vec<Step>,
    /// For a negative scenario, the failure it must produce.
    pub expected_failure: Option<ExpectedFailure>,
    /// The thresholds of `harness conform` and of shadow runs.
    pub conformance: Conformance,
}

impl Scenario {
    /// The twin's physics for this scenario: `base` with the scenario's carcass in place of
    /// its own and the scenario's `twin:` values set. Fails only where a value that is valid
    /// on the defaults is not on `base` (the loader checked them on the defaults).
    pub fn twin_model(
        &self,
        base: &twin::model::TwinConfig,
    ) -> Result<twin::model::TwinConfig, twin::model::PathError> {
        self.twin
            .iter()
            .try_fold(self.carcass.apply_to(base), |m, (path, v)| {
                m.with_path(path, *v)
            })
    }

    /// Whether a step injects or clears a fault, so the scenario needs a twin target.
    pub fn needs_twin(&self) -> bool {
        self.steps.iter().any(|s| {
            matches!(
                s.kind,
                StepKind::Inject { .. } | StepKind::ClearFault { .. }
            )
        })
    }
}

/// The carcass: a preset, the size of its viscera, whether it holds any.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Carcass {
    /// The bird.
    pub preset: CarcassPreset,
    /// The viscera's size against the preset's.
    pub viscera_scale: f64,
    /// The cavity holds no viscera.
    pub empty: bool,
}

impl Carcass {
    /// The preset as it is, with its viscera.
    pub const fn preset(preset: CarcassPreset) -> Self {
        Self {
            preset,
            viscera_scale: 1.0,
            empty: false,
        }
    }

    /// The twin's physics with this carcass.
    pub fn twin_config(&self) -> twin::model::TwinConfig {
        self.apply_to(&twin::model::TwinConfig::default())
    }

    /// `base` with its whole `carcass` section replaced by this carcass (as `twin serve
    /// --carcass` does to its `--config`).
    pub fn apply_to(&self, base: &twin::model::TwinConfig) -> twin::model::TwinConfig {
        twin::model::TwinConfig {
            carcass: twin::model::config::CarcassConfig {
                viscera_present: !self.empty,
                ..self.preset.carcass(self.viscera_scale)
            },
            ..base.clone()
        }
    }
}

/// Step kinds, as written in scenario files.
pub const STEP_KINDS: [&str; 14] = [
    "enable",
    "insert",
    "rotate",
    "grasp",
    "release",
    "retract",
    "expect",
    "hold",
    "wait",
    "estop",
    "inject",
    "expect_fault",
    "clear_fault",
    "repeat",
];
