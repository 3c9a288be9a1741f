#!/usr/bin/env python3
"""Writes the adversarial scenario corpus: one file per case and `manifest.json`, which
states each file's expected outcome (error kind, line, column, key path, words of the
message and of the hint, or `Ok`). `harness/tests/scenario_corpus.rs` asserts it.

A case is written with `§` where the error must be reported; the script removes the mark and
records its line and column (1-based, in characters). Run it after editing a case:

    python3 harness/tests/scenario_corpus/generate.py
"""

import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
MARK = "§"
HEAD = "name: corpus-case\ndescription: One mistake per file.\ncarcass: cherry-valley-duck\n"
CASES = []


def case(file, text, kind="Ok", path="", msg=(), hint=(), cls="misc", at=None):
    """A whole file; `text` may be bytes (then no mark); `at` gives (line, column) where a mark
    cannot stand (the parser's own position in a file past its limits)."""
    CASES.append(dict(file=file, text=text, kind=kind, path=path, msg=list(msg), hint=list(hint), cls=cls, at=at))


def steps(file, body, kind="Ok", path="", msg=(), hint=(), cls="misc", head=HEAD):
    """A file with the common head and `body` (YAML lines after it)."""
    case(file, head + body, kind, path, msg, hint, cls)


def step(file, line, kind, path, msg=(), hint=(), cls="misc", checks=""):
    """One step after `enable` (so it is `steps[1]`)."""
    steps(file, checks + "steps:\n  - enable: {}\n  - " + line + "\n", kind, path, msg, hint, cls)


def whole_checks(file, checks, kind, path, msg=(), hint=(), cls="bounds"):
    """Whole-run `checks:` lines, then one harmless step."""
    steps(file, "checks:\n" + checks + "steps:\n  - wait: { for_s: 0.1 }\n", kind, path, msg, hint, cls)


# 1. Targets and speeds outside the DBC command range (nothing may be clamped).
C = "command"
step("rotate-theta1-past-dbc.yaml", "rotate: { theta1_deg: §91, within_s: 2 }", "InvalidValue",
     "steps[1].rotate.theta1_deg", ["91 is outside [-90, 90] deg"], ["command range is [-90, 90] deg", "narrows"], C)
step("rotate-theta1-negative-past-dbc.yaml", "rotate: { theta1_deg: §-90.5, within_s: 2 }", "InvalidValue",
     "steps[1].rotate.theta1_deg", ["-90.5 is outside"], ["never clamped"], C)
step("rotate-theta1-180.yaml", "rotate: { theta1_deg: §180, within_s: 2 }", "InvalidValue",
     "steps[1].rotate.theta1_deg", ["180 is outside [-90, 90]"], ["GearCommand"], C)
step("rotate-speed-past-dbc.yaml", "rotate: { theta1_deg: 30, speed_deg_s: §361, within_s: 2 }", "InvalidValue",
     "steps[1].rotate.speed_deg_s", ["361 is outside [0.1, 360] deg/s"], ["SpeedLimit_deg_s carries up to 360"], C)
step("rotate-speed-zero.yaml", "rotate: { theta1_deg: 30, speed_deg_s: §0, within_s: 2 }", "InvalidValue",
     "steps[1].rotate.speed_deg_s", ["0 is outside [0.1, 360]"], ["sent as 0"], C)
step("rotate-speed-below-one-step.yaml", "rotate: { theta1_deg: 30, speed_deg_s: §0.05, within_s: 2 }",
     "InvalidValue", "steps[1].rotate.speed_deg_s", ["0.05 is outside"], ["steps of 0.1"], C)
step("rotate-speed-negative.yaml", "rotate: { theta1_deg: 30, speed_deg_s: §-5, within_s: 2 }", "InvalidValue",
     "steps[1].rotate.speed_deg_s", ["-5 is outside"], ["deg/s"], C)
step("grasp-stroke-negative.yaml", "grasp: { stroke_mm: §-0.1, within_s: 2 }", "InvalidValue",
     "steps[1].grasp.stroke_mm", ["-0.1 is outside [0, 15] mm"], ["TargetStroke_mm", "[0, 20] mm"], C)
step("grasp-stroke-minus-one.yaml", "grasp: { stroke_mm: §-1, within_s: 2 }", "InvalidValue",
     "steps[1].grasp.stroke_mm", ["-1 is outside [0, 15] mm"], ["never clamped"], C)
step("grasp-stroke-past-reel.yaml", "grasp: { stroke_mm: §15.5, within_s: 2 }", "InvalidValue",
     "steps[1].grasp.stroke_mm", ["15.5 is outside [0, 15] mm"], ["machine reaches 15 mm"], C)
step("grasp-stroke-dbc-max.yaml", "grasp: { stroke_mm: §20, within_s: 2 }", "InvalidValue",
     "steps[1].grasp.stroke_mm", ["20 is outside"], ["machine reaches 15 mm"], C)
step("grasp-speed-past-servo.yaml", "grasp: { stroke_mm: 5, speed_mm_s: §150, within_s: 2 }", "InvalidValue",
     "steps[1].grasp.speed_mm_s", ["150 is outside [0.01, 100] mm/s"], ["top speed is 100 mm/s"], C)
step("grasp-speed-past-dbc.yaml", "grasp: { stroke_mm: 5, speed_mm_s: §250, within_s: 2 }", "InvalidValue",
     "steps[1].grasp.speed_mm_s", ["250 is outside"], ["carries up to 200 mm/s"], C)
step("grasp-speed-zero.yaml", "grasp: { stroke_mm: 5, speed_mm_s: §0, within_s: 2 }", "InvalidValue",
     "steps[1].grasp.speed_mm_s", ["0 is outside [0.01, 100]"], ["would not move"], C)
step("release-speed-past-servo.yaml", "release: { speed_mm_s: §101, within_s: 2 }", "InvalidValue",
     "steps[1].release.speed_mm_s", ["101 is outside [0.01, 100] mm/s"], ["ServoCommand.SpeedLimit_mm_s"], C)
step("insert-depth-zero.yaml", "insert: { depth_mm: §0, within_s: 2 }", "InvalidValue",
     "steps[1].insert.depth_mm", ["0 is outside (0, 250] mm"], ["TargetDepth_mm"], C)
step("insert-depth-negative.yaml", "insert: { depth_mm: §-5, within_s: 2 }", "InvalidValue",
     "steps[1].insert.depth_mm", ["-5 is outside (0, 250] mm"], ["[0, 300] mm"], C)
step("insert-depth-past-stage.yaml", "insert: { depth_mm: §251, within_s: 2 }", "InvalidValue",
     "steps[1].insert.depth_mm", ["251 is outside (0, 250] mm"], ["machine reaches 250 mm"], C)
step("insert-speed-past-dbc.yaml", "insert: { depth_mm: 100, speed_mm_s: §501, within_s: 2 }", "InvalidValue",
     "steps[1].insert.speed_mm_s", ["501 is outside [0.1, 500] mm/s"], ["StageCommand.SpeedLimit_mm_s"], C)
step("insert-speed-below-one-step.yaml", "insert: { depth_mm: 100, speed_mm_s: §0.01, within_s: 2 }",
     "InvalidValue", "steps[1].insert.speed_mm_s", ["0.01 is outside"], ["steps of 0.1"], C)
step("retract-depth-negative.yaml", "retract: { depth_mm: §-1, within_s: 2 }", "InvalidValue",
     "steps[1].retract.depth_mm", ["-1 is outside [0, 250] mm"], ["never clamped"], C)
step("retract-depth-past-stage.yaml", "retract: { depth_mm: §260, within_s: 2 }", "InvalidValue",
     "steps[1].retract.depth_mm", ["260 is outside [0, 250] mm"], ["TargetDepth_mm"], C)
step("retract-speed-past-dbc.yaml", "retract: { speed_mm_s: §600, within_s: 2 }", "InvalidValue",
     "steps[1].retract.speed_mm_s", ["600 is outside"], ["500 mm/s"], C)
step("grasp-until-reels-below-zero.yaml",
     "grasp:\n      until: §{ signal: middle.theta3_deg, below: -30 }\n      within_s: 2\n"
     "      checks: { stroke: { min_mm: -5, max_mm: -1 } }", "Contradiction", "steps[1].grasp.until",
     ["reels towards the stroke bound in force (max_mm -1)"], ["raise `checks.stroke.max_mm`"], C)

# 2. Bounds of every check parameter, tolerance, clearance, limit and count.
B = "bounds"
whole_checks("joint-tolerance-huge.yaml", "  joint_limits: { tolerance_deg: §1e308 }\n", "InvalidValue",
             "checks.joint_limits.tolerance_deg", ["is outside [0, 5] deg"], ["14° range"])
whole_checks("joint-tolerance-over-five.yaml", "  joint_limits: { tolerance_deg: §5.5 }\n", "InvalidValue",
             "checks.joint_limits.tolerance_deg", ["5.5 is outside [0, 5] deg"], ["sensor noise"])
whole_checks("joint-tolerance-negative.yaml", "  joint_limits: { tolerance_deg: §-0.1 }\n", "InvalidValue",
             "checks.joint_limits.tolerance_deg", ["-0.1 is outside"], ["default 0.5°"])
whole_checks("joint-range-past-sensor.yaml", "  joint_limits:\n    left: { theta2_deg: §[-181, 100] }\n",
             "InvalidValue", "checks.joint_limits.left.theta2_deg", ["reaches outside [-180, 180] deg"],
             ["could never be reached"])
whole_checks("joint-range-huge.yaml", "  joint_limits:\n    right: { theta3_deg: §[-1e300, 1e300] }\n",
             "InvalidValue", "checks.joint_limits.right.theta3_deg", ["reaches outside"], ["JointAngles"])
whole_checks("stroke-min-past-status.yaml", "  stroke: { min_mm: §-11 }\n", "InvalidValue",
             "checks.stroke.min_mm", ["-11 is outside [-10, 15] mm"], ["ServoStatus reports the stroke from -10"])
whole_checks("stroke-max-past-reel.yaml", "  stroke: { max_mm: §16 }\n", "InvalidValue",
             "checks.stroke.max_mm", ["16 is outside [-10, 15] mm"], ["cannot reel past 15 mm"])
whole_checks("stroke-rate-at-status-max.yaml", "  stroke: { max_rate_mm_s: §300 }\n", "InvalidValue",
             "checks.stroke.max_rate_mm_s", ["300 is outside (0, 300) mm/s"], ["could never be exceeded"])
whole_checks("stroke-rate-zero.yaml", "  stroke: { max_rate_mm_s: §0 }\n", "InvalidValue",
             "checks.stroke.max_rate_mm_s", ["0 is outside (0, 300)"], ["±300 mm/s"])
whole_checks("stroke-rate-huge.yaml", "  stroke: { max_rate_mm_s: §1e9 }\n", "InvalidValue",
             "checks.stroke.max_rate_mm_s", ["1000000000 is outside"], ["ServoStatus"])
whole_checks("finger-clearance-negative.yaml", "  interference: { min_finger_clearance_mm: §-0.1 }\n",
             "InvalidValue", "checks.interference.min_finger_clearance_mm", ["-0.1 is outside [0, 100] mm"],
             ["overlap unseen"])
whole_checks("finger-clearance-huge.yaml", "  interference: { min_finger_clearance_mm: §101 }\n",
             "InvalidValue", "checks.interference.min_finger_clearance_mm", ["101 is outside"], ["wider than the hand"])
whole_checks("carcass-clearance-deep-overlap.yaml", "  interference: { min_carcass_clearance_mm: §-51 }\n",
             "InvalidValue", "checks.interference.min_carcass_clearance_mm", ["-51 is outside [-50, 100] mm"],
             ["soft tissue"])
whole_checks("carcass-clearance-minus-huge.yaml", "  interference: { min_carcass_clearance_mm: §-1e6 }\n",
             "InvalidValue", "checks.interference.min_carcass_clearance_mm", ["is outside [-50, 100] mm"],
             ["73 mm cavity"])
whole_checks("cycle-tolerance-hundred.yaml", "  cycle_time: { tolerance_pct: §100 }\n", "InvalidValue",
             "checks.cycle_time.tolerance_pct", ["100 is outside (0, 100) %"], ["lost frame"])
whole_checks("cycle-tolerance-zero.yaml", "  cycle_time: { tolerance_pct: §0 }\n", "InvalidValue",
             "checks.cycle_time.tolerance_pct", ["0 is outside (0, 100) %"], ["skips one cycle"])
whole_checks("cycle-tolerance-thousand.yaml", "  cycle_time: { tolerance_pct: §1000 }\n", "InvalidValue",
             "checks.cycle_time.tolerance_pct", ["1000 is outside"], ["lost frame"])
whole_checks("bus-error-frames-u32-max.yaml", "  bus_health: { max_error_frames: §4294967295 }\n",
             "InvalidValue", "checks.bus_health.max_error_frames", ["4294967295 is outside [0, 1090]"],
             ["1090 frames/s"])
whole_checks("bus-unknown-ids-past-second.yaml", "  bus_health: { max_unknown_ids: §1091 }\n", "InvalidValue",
             "checks.bus_health.max_unknown_ids", ["1091 is outside [0, 1090]"], ["down or garbled"])
whole_checks("bus-counter-gaps-huge.yaml", "  bus_health: { max_counter_gaps: §100000 }\n", "InvalidValue",
             "checks.bus_health.max_counter_gaps", ["100000 is outside [0, 1090]"], ["one second"])
whole_checks("bus-crc-failures-huge.yaml", "  bus_health: { max_crc_failures: §5000 }\n", "InvalidValue",
             "checks.bus_health.max_crc_failures", ["5000 is outside"], ["cyclic traffic"])
whole_checks("bus-load-hundred.yaml", "  bus_health: { max_load_pct: §100 }\n", "InvalidValue",
             "checks.bus_health.max_load_pct", ["100 is outside (0, 80] %"], ["arbitration"])
whole_checks("bus-load-zero.yaml", "  bus_health: { max_load_pct: §0 }\n", "InvalidValue",
             "checks.bus_health.max_load_pct", ["0 is outside (0, 80] %"], ["29.4 %"])
step("slack-zero.yaml", "inject: { fault: tendon_slack, extra_mm: §0 }", "InvalidValue",
     "steps[1].inject.extra_mm", ["0 is outside (0, 50] mm"], ["off its roller"], B)
step("slack-huge.yaml", "inject: { fault: tendon_slack, extra_mm: §51 }", "InvalidValue",
     "steps[1].inject.extra_mm", ["51 is outside (0, 50] mm"], ["full-bend stroke"], B)
step("noise-zero.yaml", "inject: { fault: sensor_noise, std_deg: §0 }", "InvalidValue",
     "steps[1].inject.std_deg", ["0 is outside (0, 90] deg"], ["whole ±180° range"], B)
step("noise-huge.yaml", "inject: { fault: sensor_noise, std_deg: §91 }", "InvalidValue",
     "steps[1].inject.std_deg", ["91 is outside"], ["standard deviation"], B)
step("offset-past-sensor.yaml", "inject: { fault: sensor_offset, joint: left.theta2_deg, offset_deg: §181 }",
     "InvalidValue", "steps[1].inject.offset_deg", ["181 is outside [-180, 180] deg"], ["±180°"], B)
step("within-below-tick.yaml", "wait: { for_s: §0.0005 }", "InvalidValue", "steps[1].wait.for_s",
     ["0.0005 is outside [0.001, 3600] s"], ["1 ms ticks"], B)
step("within-zero.yaml", "expect: { signal: stroke_mm, within_s: §0, below: 1 }", "InvalidValue",
     "steps[1].expect.within_s", ["0 is outside [0.001, 3600] s"], ["1 ms ticks"], B)
step("within-past-hour.yaml", "insert: { depth_mm: 100, within_s: §3601 }", "InvalidValue",
     "steps[1].insert.within_s", ["3601 is outside [0.001, 3600] s"], ["an hour is a typo"], B)
step("enable-within-huge.yaml", "expect_fault: { board: servo, code: Watchdog, within_s: §1e12 }", "InvalidValue",
     "steps[1].expect_fault.within_s", ["is outside [0.001, 3600] s"], ["1 ms ticks"], B)
steps("timeout-huge.yaml", "timeout_s: §1e9\nsteps:\n  - wait: { for_s: 1 }\n", "InvalidValue", "timeout_s",
      ["1000000000 is outside [0.001, 86400] s"], ["a day is the longest"], B)
step("expect-value-past-sensor.yaml", "expect: { signal: left.theta2_deg, within_s: 1, value: §181, tolerance: 1 }",
     "InvalidValue", "steps[1].expect.value", ["181 is outside [-180, 180] deg"], ["JointAngles"], B)
step("expect-below-past-status.yaml", "expect: { signal: stroke_mm, within_s: 1, below: §500 }", "InvalidValue",
     "steps[1].expect.below", ["500 is outside [-10, 30] mm"], ["ServoStatus carries it"], B)
step("expect-above-current-negative.yaml", "expect: { signal: servo.current_a, within_s: 1, above: §-1 }",
     "InvalidValue", "steps[1].expect.above", ["-1 is outside [0, 5.1] A"], ["ServoStatus"], B)
step("expect-tolerance-zero.yaml", "expect: { signal: stroke_mm, within_s: 1, value: 5, tolerance: §0 }",
     "InvalidValue", "steps[1].expect.tolerance", ["0 is outside (0, 40] mm"], ["tolerance is > 0"], B)
step("hold-tolerance-past-span.yaml", "hold: { for_s: 1, signal: left.theta1_deg, value: 0, tolerance: §361 }",
     "InvalidValue", "steps[1].hold.tolerance", ["361 is outside (0, 360] deg"], ["span of left.theta1_deg"], B)
step("hold-between-past-sensor.yaml", "hold: { for_s: 1, signal: right.theta3_deg, between: §[-200, 0] }",
     "InvalidValue", "steps[1].hold.between", ["reaches outside [-180, 180] deg"], ["JointAngles"], B)
step("hold-near-covers-everything.yaml", "hold: { for_s: 1, signal: left.theta1_deg, value: §0, tolerance: 180 }",
     "Contradiction", "steps[1].hold.value", ["holds for every reading", "cannot fail"], ["narrow the condition"], B)
step("hold-below-top-of-range.yaml", "hold: { for_s: 1, signal: stroke_mm, below: §30 }", "Contradiction",
     "steps[1].hold.below", ["`≤ 30` holds for every reading of stroke_mm"], ["inside [-10, 30] mm"], B)
step("expect-above-bottom-of-range.yaml", "expect: { signal: gear.angle_deg, within_s: 1, above: §-180 }",
     "Contradiction", "steps[1].expect.above", ["cannot fail"], ["GearStatus"], B)
step("hold-between-whole-range.yaml", "hold: { for_s: 1, signal: stage.depth_mm, between: §[0, 655.35] }",
     "Contradiction", "steps[1].hold.between", ["holds for every reading of stage.depth_mm"], ["StageStatus"], B)
step("until-above-bottom-of-range.yaml",
     "grasp: { until: { signal: servo.current_a, above: §0 }, within_s: 2 }", "Contradiction",
     "steps[1].grasp.until.above", ["cannot fail"], ["narrow"], B)
step("step-override-tolerance-huge.yaml",
     "wait:\n      for_s: 1\n      checks: { joint_limits: { tolerance_deg: §90 } }", "InvalidValue",
     "steps[1].wait.checks.joint_limits.tolerance_deg", ["90 is outside [0, 5] deg"], ["sensor noise"], B)
step("tension-past-model.yaml", "expect: { signal: tension_n, within_s: 1, above: §600 }", "InvalidValue",
     "steps[1].expect.above", ["600 is outside [0, 500] N"], ["stalls at 1500 N·mm"], B)

# 2b. Contradictions.
K = "contradiction"
whole_checks("stroke-min-above-max.yaml", "  stroke: { min_mm: 5, max_mm: §4 }\n", "Contradiction",
             "checks.stroke.max_mm", ["min_mm 5 is not below max_mm 4"], ["min_mm must be less than max_mm"], K)
step("step-min-above-run-max.yaml", "wait:\n      for_s: 1\n      checks: { stroke: { min_mm: §9.6 } }",
     "Contradiction", "steps[1].wait.checks.stroke.min_mm", ["min_mm 9.6 is not below max_mm 9.5"],
     ["merged with the whole-run values"], K)
whole_checks("joint-range-empty.yaml", "  joint_limits:\n    left: { theta1_deg: §[10, 10] }\n", "Contradiction",
             "checks.joint_limits.left.theta1_deg", ["[10, 10] is empty"], ["lo < hi"], K)
steps("expected-signal-not-of-stroke.yaml",
      "steps:\n  - wait: { for_s: 1 }\nexpected_failure:\n  check: stroke\n  signal: §left.theta1_deg\n",
      "Contradiction", "expected_failure.signal", ["check `stroke` never reports signal `left.theta1_deg`"],
      ["`stroke_mm`", "`servo.speed_mm_s`"], K)
steps("expected-signal-not-of-joint-limits.yaml",
      "steps:\n  - wait: { for_s: 1 }\nexpected_failure: { check: joint_limits, signal: §stroke_mm }\n",
      "Contradiction", "expected_failure.signal", ["never reports signal `stroke_mm`"], ["`left.theta1_deg`"], K)
steps("expected-signal-not-of-interference.yaml",
      "steps:\n  - wait: { for_s: 1 }\nexpected_failure: { check: interference, signal: §gear.angle_deg }\n",
      "Contradiction", "expected_failure.signal", ["never reports"], ["`clearance.finger_mm`"], K)
steps("expected-signal-of-cycle-time.yaml",
      "steps:\n  - wait: { for_s: 1 }\nexpected_failure: { check: cycle_time, signal: §stroke_mm }\n",
      "Contradiction", "expected_failure.signal", ["check `cycle_time` never reports"], ["drop `signal`"], K)
steps("expected-signal-of-bus-health.yaml",
      "steps:\n  - wait: { for_s: 1 }\nexpected_failure: { check: bus_health, signal: §stroke_mm }\n",
      "Contradiction", "expected_failure.signal", ["never reports"], ["drop `signal`"], K)
steps("expected-signal-of-step.yaml",
      "steps:\n  - wait: { for_s: 1 }\nexpected_failure: { check: step, signal: §stroke_mm }\n",
      "Contradiction", "expected_failure.signal", ["check `step` never reports"], ["its own message"], K)
steps("expected-check-disabled-everywhere.yaml",
      "checks:\n  stroke: { enabled: false }\nsteps:\n  - wait:\n      for_s: 1\n"
      "expected_failure: { check: §stroke }\n", "Contradiction", "expected_failure.check",
      ["disabled for the whole run and in every step"], ["enable `checks.stroke`"], K)
steps("expected-check-disabled-in-every-step.yaml",
      "checks:\n  faults: { enabled: false }\nsteps:\n  - wait:\n      for_s: 1\n"
      "      checks: { faults: { enabled: false } }\nexpected_failure: { check: §faults }\n",
      "Contradiction", "expected_failure.check", ["disabled for the whole run and in every step"], ["faults"], K)
steps("expected-check-enabled-in-one-step.yaml",
      "checks:\n  stroke: { enabled: false }\nsteps:\n  - grasp:\n      stroke_mm: 9\n      within_s: 2\n"
      "      checks: { stroke: { enabled: true, max_mm: 8 } }\nexpected_failure: { check: stroke, signal: stroke_mm }\n",
      cls=K)
step("expect-fault-code-none.yaml", "expect_fault: { board: servo, code: §None, within_s: 1 }", "Contradiction",
     "steps[1].expect_fault.code", ["`None` is the code of no fault"], ["`Watchdog`"], K)
whole_checks("allowed-fault-none.yaml", "  faults:\n    allowed:\n      - { board: gear, code: Stall }\n"
             "      - { code: §None }\n", "Contradiction", "checks.faults.allowed[1].code",
             ["`None` is the code of no fault"], ["name the fault"], K)
step("enable-nothing.yaml", "§enable: { servo: false, gear: false, stage: false }", "Contradiction",
     "steps[1].enable", ["enables no drive"], ["`enable: {}` enables all"], K)
step("grasp-until-no-wait.yaml",
     "grasp: { until: { signal: stroke_mm, above: 5 }, no_wait: §true }", "Contradiction",
     "steps[1].grasp.no_wait", ["always waits for its condition"], ["drop `no_wait`"], K)
step("grasp-stroke-and-until.yaml",
     "§grasp: { stroke_mm: 5, until: { signal: stroke_mm, above: 5 }, within_s: 2 }", "Contradiction",
     "steps[1].grasp", ["exactly one of `stroke_mm` and `until`"], ["stroke_mm: 7.5"], K)
step("grasp-neither-stroke-nor-until.yaml", "§grasp: { within_s: 2 }", "Contradiction", "steps[1].grasp",
     ["exactly one of `stroke_mm` and `until`"], ["until:"], K)
step("expect-value-and-below.yaml", "§expect: { signal: stroke_mm, within_s: 1, value: 3, tolerance: 1, below: 4 }",
     "Contradiction", "steps[1].expect", ["more than one condition given"], ["exactly one of"], K)
step("until-below-and-above.yaml", "grasp: { until: §{ signal: stroke_mm, below: 9, above: 1 }, within_s: 2 }",
     "Contradiction", "steps[1].grasp.until", ["more than one condition given"], ["`below` or `above`"], K)
step("expect-no-condition.yaml", "§expect: { signal: stroke_mm, within_s: 1 }", "InvalidValue", "steps[1].expect",
     ["no condition given"], ["exactly one of"], K)
step("hold-tolerance-without-value.yaml", "hold: { for_s: 1, signal: stroke_mm, below: 3, tolerance: §1 }",
     "InvalidValue", "steps[1].hold.tolerance", ["`tolerance` only goes with `value`"], ["exactly one of"], K)
step("offset-zero.yaml", "inject: { fault: sensor_offset, joint: left.theta2_deg, offset_deg: §0 }",
     "Contradiction", "steps[1].inject.offset_deg", ["an offset of 0 injects nothing"], ["offset_deg: 5"], K)
step("motion-within-and-no-wait.yaml", "rotate: { theta1_deg: 30, within_s: §2, no_wait: true }", "InvalidValue",
     "steps[1].rotate.within_s", ["no meaning with `no_wait: true`"], ["drop `within_s`"], K)
step("motion-no-wait-false-without-within.yaml", "release: { no_wait: §false }", "MissingKey",
     "steps[1].release", ["missing key `within_s`"], ["`no_wait: true`"], K)
steps("timeout-shorter-than-waits.yaml", "timeout_s: §1\nsteps:\n  - wait: { for_s: 0.8 }\n  - wait: { for_s: 0.8 }\n",
      "InvalidValue", "timeout_s", ["the waits and holds alone take 1.600 s"], ["raise `timeout_s`"], K)
whole_checks("middle-finger-theta1-limit.yaml", "  joint_limits:\n    middle: { theta1_deg: §[-10, 10] }\n",
             "InvalidValue", "checks.joint_limits.middle.theta1_deg", ["the middle finger has no theta1"],
             ["only the side fingers"], K)

# 3. Numbers: NaN, infinities, overflow, integers beyond their type.
N = "numbers"
step("nan-theta1.yaml", "rotate: { theta1_deg: §.nan, within_s: 2 }", "InvalidNumber", "steps[1].rotate.theta1_deg",
     ["NaN is not a finite number"], ["`.nan` and `.inf` are not"], N)
step("nan-capitalised.yaml", "wait: { for_s: §.NaN }", "InvalidNumber", "steps[1].wait.for_s",
     ["NaN is not a finite number"], ["finite number"], N)
step("inf-stroke.yaml", "grasp: { stroke_mm: §.inf, within_s: 2 }", "InvalidNumber", "steps[1].grasp.stroke_mm",
     ["inf is not a finite number"], ["[0, 15] mm"], N)
step("minus-inf-depth.yaml", "retract: { depth_mm: §-.inf, within_s: 2 }", "InvalidNumber",
     "steps[1].retract.depth_mm", ["-inf is not a finite number"], ["finite"], N)
step("overflow-speed.yaml", "rotate: { theta1_deg: 30, speed_deg_s: §1e400, within_s: 2 }", "InvalidNumber",
     "steps[1].rotate.speed_deg_s", ["`1e400` overflows a 64-bit float"], ["finite number"], N)
step("overflow-negative.yaml", "rotate: { theta1_deg: §-1e400, within_s: 2 }", "InvalidNumber",
     "steps[1].rotate.theta1_deg", ["`-1e400` overflows"], ["finite"], N)
step("nan-in-between.yaml", "hold: { for_s: 1, signal: stroke_mm, between: §[.nan, 1] }", "InvalidNumber",
     "steps[1].hold.between", ["NaN is not a finite number"], ["[-10, 30] mm"], N)
step("overflow-in-between.yaml", "hold: { for_s: 1, signal: stroke_mm, between: [0, §1e999] }", "InvalidNumber",
     "steps[1].hold.between[1]", ["`1e999` overflows"], ["finite"], N)
step("nan-tolerance.yaml", "expect: { signal: stroke_mm, within_s: 1, value: 3, tolerance: §.nan }",
     "InvalidNumber", "steps[1].expect.tolerance", ["NaN is not a finite number"], ["tolerance"], N)
whole_checks("inf-tolerance-deg.yaml", "  joint_limits: { tolerance_deg: §.inf }\n", "InvalidNumber",
             "checks.joint_limits.tolerance_deg", ["inf is not a finite number"], ["[0, 5] deg"], N)
whole_checks("inf-joint-range.yaml", "  joint_limits:\n    left: { theta1_deg: §[-.inf, .inf] }\n",
             "InvalidNumber", "checks.joint_limits.left.theta1_deg", ["-inf is not a finite number"], ["[-180, 180]"], N)
steps("nan-timeout.yaml", "timeout_s: §.nan\nsteps:\n  - wait: { for_s: 1 }\n", "InvalidNumber", "timeout_s",
      ["NaN is not a finite number"], ["[0.001, 86400] s"], N)
steps("seed-past-u64.yaml", "seed: §18446744073709551616\nsteps:\n  - wait: { for_s: 1 }\n", "InvalidNumber",
      "seed", ["`18446744073709551616` is larger than 18446744073709551615"], ["whole number from 0"], N)
steps("seed-huge.yaml", "seed: §123456789012345678901234567890\nsteps:\n  - wait: { for_s: 1 }\n",
      "InvalidNumber", "seed", ["is larger than 18446744073709551615"], ["whole number"], N)
steps("seed-negative.yaml", "seed: §-1\nsteps:\n  - wait: { for_s: 1 }\n", "InvalidNumber", "seed",
      ["`-1` is negative"], ["from 0 to 18446744073709551615"], N)
steps("seed-fraction.yaml", "seed: §1.5\nsteps:\n  - wait: { for_s: 1 }\n", "InvalidNumber", "seed",
      ["`1.5` is not a whole number"], ["whole number"], N)
steps("seed-nan.yaml", "seed: §.nan\nsteps:\n  - wait: { for_s: 1 }\n", "InvalidNumber", "seed",
      ["`.nan` is not a whole number"], ["whole number"], N)
steps("seed-exponent.yaml", "seed: §1e3\nsteps:\n  - wait: { for_s: 1 }\n", "InvalidNumber", "seed",
      ["`1e3` is not a whole number"], ["whole number"], N)
steps("seed-max-is-fine.yaml", "seed: 18446744073709551615\nsteps:\n  - wait: { for_s: 1 }\n", cls=N)
whole_checks("count-past-u32.yaml", "  bus_health: { max_error_frames: §4294967296 }\n", "InvalidNumber",
             "checks.bus_health.max_error_frames", ["larger than 4294967295"], ["whole number"], N)
whole_checks("count-negative.yaml", "  bus_health: { max_unknown_ids: §-1 }\n", "InvalidNumber",
             "checks.bus_health.max_unknown_ids", ["`-1` is negative"], ["whole number"], N)
whole_checks("count-fraction.yaml", "  bus_health: { max_counter_gaps: §0.5 }\n", "InvalidNumber",
             "checks.bus_health.max_counter_gaps", ["`0.5` is not a whole number"], ["whole number"], N)
step("digit-separator.yaml", "insert: { depth_mm: §1_000, within_s: 2 }", "InvalidNumber",
     "steps[1].insert.depth_mm", ["`1_000` has a digit separator"], ["YAML 1.2 numbers have none"], N)
step("number-as-text.yaml", "rotate: { theta1_deg: §\"60\", within_s: 2 }", "WrongType",
     "steps[1].rotate.theta1_deg", ["expected a number"], ["write a number"], N)

# 4. Size: the parser's node budget, nesting, aliases.
S = "size"
# Past the node budget by plain size: built in `scenario_corpus.rs` (a file of 200 001
# nodes would be 400 kB in the repository).
laughs = "".join(f"{c}: &{c} [" + ",".join([f"*{p}"] * 10) + "]\n" for p, c in zip("abcdefgh", "bcdefghi"))
case("billion-laughs.yaml", "a: &a [x,x,x,x,x,x,x,x,x,x]\n" + laughs + HEAD + "steps:\n  - wait: { for_s: 1 }\n",
     "TooLarge", "", ["too large: 200001 nodes, limit 200000"], ["200000 nodes"], S, at=(6, 8))
case("deep-flow-nesting.yaml", HEAD + "steps: " + "[" * 300 + "]" * 300 + "\n", "TooLarge", "",
     ["nested too deeply"], ["16 levels of nesting"], S, at=(4, 24))
block = "".join(" " * (2 * i + 2) + "-\n" for i in range(40))
case("deep-block-nesting.yaml", HEAD + "steps:\n" + block, "TooLarge", "", ["nested too deeply: depth 17, limit 16"],
     ["levels of nesting"], S, at=(20, 33))
aliases = "".join(f"  - wait: *w\n" for _ in range(1100))
case("too-many-aliases.yaml", HEAD + "steps:\n  - wait: &w { for_s: 0.001 }\n" + aliases, "TooLarge", "",
     ["too many aliases: 1001, limit 1000"], ["200000 nodes"], S, at=(1006, 11))
case("anchors-and-aliases-are-fine.yaml", HEAD + "steps:\n  - wait: &w { for_s: 0.1 }\n  - wait: *w\n", cls=S)
case("deep-but-legal.yaml", HEAD + "steps:\n  - retract:\n      within_s: 3\n      checks:\n        joint_limits:\n"
     "          left: { theta1_deg: [-80, 80] }\n", cls=S)

# 5. Names and text that reach reports, thread names and file names.
T = "text"
def named(file, name, msg, hint=("lowercase letters, digits",)):
    case(file, f"name: §{name}\ndescription: A name that breaks the pattern.\ncarcass: cherry-valley-duck\n"
         "steps:\n  - wait: { for_s: 1 }\n", "InvalidText", "name", msg, hint, T)
named("name-uppercase.yaml", "Full-Cycle", ["the name contains `F`"])
named("name-space.yaml", "\"full cycle\"", ["the name contains the space character U+0020"])
named("name-nul.yaml", "\"grasp\\0\"", ["the name contains the control character U+0000", "grasp\\u{0}"])
named("name-newline.yaml", "\"grasp\\nPASS  forged\"", ["U+000A", "grasp\\nPASS"])
named("name-too-long.yaml", "a" * 65, ["65 characters, limit 64"])
named("name-empty.yaml", "\"\"", ["the name is empty"])
named("name-leading-dash.yaml", "-x", ["start and end with a letter or digit"])
named("name-trailing-dot.yaml", "grasp.", ["start and end with a letter or digit"])
named("name-path.yaml", "../../etc/passwd", ["the name contains `/`"])
named("name-unicode.yaml", "grätsche", ["the name contains `ä`"])
named("name-bidi.yaml", "\"ab\\u202ecd\"", ["U+202E"])
case("name-number.yaml", "name: §123\ndescription: A name YAML reads as a number.\ncarcass: cherry-valley-duck\n"
     "steps:\n  - wait: { for_s: 1 }\n", "WrongType", "name", ["`123` is a number or a boolean in YAML, not text"],
     ["quote it"], T)
case("name-quoted-number-is-fine.yaml", "name: \"123\"\ndescription: A quoted name.\ncarcass: cherry-valley-duck\n"
     "steps:\n  - wait: { for_s: 1 }\n", cls=T)
def described(file, desc, msg, kind="InvalidText", hint=("one paragraph",)):
    mark = "" if MARK in desc else MARK
    case(file, f"name: corpus-case\ndescription: {mark}{desc}\ncarcass: cherry-valley-duck\n"
         "steps:\n  - wait: { for_s: 1 }\n", kind, "description", msg, hint, T)
described("description-literal-block.yaml", "|\n  §line one\n  line two", ["control character U+000A"])
described("description-tab.yaml", "\"tab\\there\"", ["U+0009"])
described("description-nul.yaml", "\"nul\\0here\"", ["U+0000"])
described("description-forged-line.yaml", "\"ok\\nPASS  over-rotation  all checks passed\"", ["U+000A"])
described("description-escape-sequence.yaml", "\"colour \\e[31mred\"", ["U+001B"])
described("description-empty.yaml", "\"\"", ["`description` is empty"])
described("description-blank.yaml", "\"   \"", ["`description` is empty"])
described("description-too-long.yaml", "x" * 2001, ["2001 characters, limit 2000"])
described("description-bool.yaml", "true", ["`true` is a number or a boolean in YAML, not text"], "WrongType", ["quote it"])
described("description-number.yaml", "1.5", ["`1.5` is a number or a boolean in YAML, not text"], "WrongType", ["quote it"])
case("description-yes-is-text.yaml", "name: corpus-case\ndescription: yes\ncarcass: cherry-valley-duck\n"
     "steps:\n  - wait: { for_s: 1 }\n", cls=T)
described("description-null.yaml", "~", ["an empty value (`null`)"], "WrongType", ["write the text"])
case("description-folded-is-fine.yaml", "name: corpus-case\ndescription: >\n  A folded block\n  on two lines.\n"
     "carcass: cherry-valley-duck\nsteps:\n  - wait: { for_s: 1 }\n", cls=T)
step("key-forged-line.yaml", "wait: { for_s: 1, §\"x\\nPASS  forged\": 2 }", "UnknownKey", "steps[1].wait.x\\nPASS  forged",
     ["unknown key `x\\nPASS  forged`"], ["allowed keys here"], T)
step("signal-forged-line.yaml", "expect: { signal: §\"stroke_mm\\nPASS\", within_s: 1, below: 3 }", "UnknownSignal",
     "steps[1].expect.signal", ["unknown signal `stroke_mm\\nPASS`"], ["signals are"], T)

# 7. YAML 1.1 booleans, rejected where a bool is expected.
Y = "yaml11-bool"
for word in ["yes", "no", "on", "off", "y", "n", "Yes", "ON"]:
    whole_checks(f"bool-{word.lower()}{'-cap' if word != word.lower() else ''}.yaml",
                 f"  stroke: {{ enabled: §{word} }}\n", "WrongType", "checks.stroke.enabled",
                 [f"`{word}` is not a boolean"], ["YAML 1.2"], Y)
step("bool-no-wait-yes.yaml", "grasp: { stroke_mm: 5, no_wait: §yes }", "WrongType", "steps[1].grasp.no_wait",
     ["`yes` is not a boolean"], ["`true` or `false`"], Y)
step("bool-enable-off.yaml", "enable: { servo: §off }", "WrongType", "steps[1].enable.servo",
     ["`off` is not a boolean"], ["`true` or `false`"], Y)
step("bool-number.yaml", "enable: { gear: §1 }", "WrongType", "steps[1].enable.gear", ["`1` is not a boolean"],
     ["`true` or `false`"], Y)

# Required fault parameters, and no others.
F = "faults"
step("noise-missing-std.yaml", "inject: { fault: §sensor_noise }", "InvalidValue", "steps[1].inject.fault",
     ["fault `sensor_noise` needs `std_deg`"], ["`sensor_noise` takes `std_deg`"], F)
step("offset-missing-joint.yaml", "inject: { fault: §sensor_offset, offset_deg: 3 }", "InvalidValue",
     "steps[1].inject.fault", ["needs `joint`"], ["takes `joint` and `offset_deg`"], F)
step("offset-missing-offset.yaml", "inject: { fault: §sensor_offset, joint: left.theta3_deg }", "InvalidValue",
     "steps[1].inject.fault", ["needs `offset_deg`"], ["takes `joint` and `offset_deg`"], F)
step("silent-missing-board.yaml", "inject: { fault: §board_silent }", "InvalidValue", "steps[1].inject.fault",
     ["needs `board`"], ["takes `board`"], F)
step("break-with-parameter.yaml", "inject: { fault: tendon_break, extra_mm: §2 }", "InvalidValue",
     "steps[1].inject.extra_mm", ["`extra_mm` does not apply to fault `tendon_break`"], ["takes no parameters"], F)
step("slack-with-std.yaml", "inject: { fault: tendon_slack, extra_mm: 1, std_deg: §2 }", "InvalidValue",
     "steps[1].inject.std_deg", ["`std_deg` does not apply to fault `tendon_slack`"], ["takes `extra_mm`"], F)
step("offset-joint-not-a-joint.yaml", "inject: { fault: sensor_offset, joint: §stroke_mm, offset_deg: 3 }",
     "InvalidValue", "steps[1].inject.joint", ["`stroke_mm` is not a joint angle"], ["left.theta2_deg"], F)
step("unknown-fault.yaml", "inject: { fault: §tendon_snap }", "WrongType", "steps[1].inject.fault",
     ["unknown value `tendon_snap`"], ["allowed values"], F)
step("unknown-board.yaml", "expect_fault: { board: §motor, code: Stall, within_s: 1 }", "WrongType",
     "steps[1].expect_fault.board", ["unknown value `motor`"], ["`servo`"], F)
# `clear_fault`: a fault an earlier step injects, with that fault's keys.
step("clear-never-injected.yaml", "clear_fault: { fault: §servo_stall }", "Contradiction",
     "steps[1].clear_fault.fault", ["`servo_stall` is cleared here, but no earlier step injects it"],
     ["inject it first", "drop this `clear_fault`"], F)
steps("clear-before-inject-in-repeat.yaml", "steps:\n  - repeat:\n      times: 2\n      steps:\n"
      "        - clear_fault: { fault: §heartbeat_stop }\n        - inject: { fault: heartbeat_stop }\n",
      "Contradiction", "steps[0].repeat.steps[0].clear_fault.fault", ["no earlier step injects it"],
      ["inject it first"], F)
steps("clear-other-fault-injected.yaml", "steps:\n  - inject: { fault: gear_stall }\n"
      "  - clear_fault: { fault: §servo_stall }\n", "Contradiction", "steps[1].clear_fault.fault",
      ["`servo_stall` is cleared here"], ["`inject` of `servo_stall`"], F)
step("clear-unknown-fault.yaml", "clear_fault: { fault: §servo_stal }", "WrongType", "steps[1].clear_fault.fault",
     ["unknown value `servo_stal`"], ["did you mean `servo_stall`?"], F)
steps("clear-silent-missing-board.yaml", "steps:\n  - inject: { fault: board_silent, board: gear }\n"
      "  - clear_fault: { fault: §board_silent }\n", "InvalidValue", "steps[1].clear_fault.fault",
      ["clearing `board_silent` needs `board`"], ["takes `board`"], F)
step("clear-stall-with-board.yaml", "clear_fault: { fault: servo_stall, board: §servo }", "InvalidValue",
     "steps[1].clear_fault.board", ["`board` does not apply to clearing `servo_stall`"], ["takes no parameters"], F)
step("clear-noise-with-std.yaml", "clear_fault: { fault: sensor_noise, §std_deg: 0 }", "UnknownKey",
     "steps[1].clear_fault.std_deg", ["unknown key `std_deg`"], ["`fault`, `joint`, `board`"], F)
steps("clear-tendon-break.yaml", "steps:\n  - inject: { fault: tendon_break }\n"
      "  - clear_fault: { fault: §tendon_break }\n", "InvalidValue", "steps[1].clear_fault.fault",
      ["a broken tendon cannot be cleared"], ["a new run", "`tendon_slack`"], F)
steps("clear-offset-not-a-joint.yaml", "steps:\n  - inject: { fault: sensor_offset, joint: left.theta2_deg, offset_deg: 3 }\n"
      "  - clear_fault: { fault: sensor_offset, joint: §stroke_mm }\n", "InvalidValue",
      "steps[1].clear_fault.joint", ["`stroke_mm` is not a joint angle"], ["left.theta2_deg"], F)
steps("clear-each-kind.yaml", "steps:\n" + "".join(
    f"  - inject: {{ fault: {i} }}\n  - clear_fault: {{ fault: {c} }}\n" for i, c in [
        ("servo_stall", "servo_stall"), ("gear_stall", "gear_stall"), ("stage_stall", "stage_stall"),
        ("tendon_slack, extra_mm: 1", "tendon_slack"), ("sensor_noise, std_deg: 0.5", "sensor_noise"),
        ("sensor_offset, joint: left.theta2_deg, offset_deg: 3", "sensor_offset, joint: left.theta2_deg"),
        ("sensor_offset, joint: right.theta1_deg, offset_deg: 3", "sensor_offset"),
        ("board_silent, board: gear", "board_silent, board: gear"), ("heartbeat_stop", "heartbeat_stop")]),
      cls=F)

# Step kinds with values of the wrong type.
W = "wrong-type"
for kind, value, col_word in [
    ("enable", "[]", "step"), ("insert", "5", "step"), ("rotate", "sixty", "step"), ("grasp", "[1, 2]", "step"),
    ("release", "true", "step"), ("retract", "fast", "step"), ("expect", "stroke_mm", "step"),
    ("hold", "3", "step"), ("wait", "[0.5]", "step"), ("estop", "now", "step"), ("inject", "tendon_break", "step"),
    ("expect_fault", "servo", "step"), ("clear_fault", "servo_stall", "step"),
]:
    step(f"wrong-type-{kind.replace('_', '-')}.yaml", f"{kind}: §{value}", "WrongType", f"steps[1].{kind}",
         ["expected"], [], W)
step("wrong-type-depth-list.yaml", "insert: { depth_mm: §[180], within_s: 2 }", "WrongType",
     "steps[1].insert.depth_mm", ["expected a single value, not a list or a mapping"], [], W)
step("wrong-type-signal-number.yaml", "expect: { signal: §5, within_s: 1, below: 3 }", "WrongType",
     "steps[1].expect.signal", ["`5` is a number or a boolean in YAML, not text"], ["quote it"], W)
step("wrong-type-between-scalar.yaml", "hold: { for_s: 1, signal: stroke_mm, between: §5 }", "WrongType",
     "steps[1].hold.between", ["expected"], [], W)
step("wrong-type-between-three.yaml", "hold: { for_s: 1, signal: stroke_mm, §between: [1, 2, 3] }", "WrongType",
     "steps[1].hold.between", ["expected `[lo, hi]`, a list of two numbers"], [], W)
step("wrong-type-until-scalar.yaml", "grasp: { until: §stroke_mm, within_s: 2 }", "WrongType",
     "steps[1].grasp.until", ["expected a mapping"], [], W)
step("wrong-type-checks-list.yaml", "wait: { for_s: 1, checks: §[stroke] }", "WrongType",
     "steps[1].wait.checks", ["expected a mapping"], [], W)
steps("wrong-type-steps-mapping.yaml", "steps: §{ wait: { for_s: 1 } }\n", "WrongType", "steps",
      ["expected"], ["list"], W)
steps("wrong-type-carcass.yaml", "steps:\n  - wait: { for_s: 1 }\n", cls=W)
case("wrong-type-carcass-unknown.yaml", "name: corpus-case\ndescription: An unknown carcass.\n§carcass: chicken\n"
     "steps:\n  - wait: { for_s: 1 }\n", "WrongType", "carcass", ["unknown value `chicken`"],
     ["cherry-valley-duck"], W)
step("step-two-keys.yaml", "wait: { for_s: 1 }\n    §estop: {}", "WrongType", "steps[1].estop", ["one-key mapping"],
     ["step kinds are"], W)
step("step-scalar.yaml", "§estop", "WrongType", "steps[1]", ["one-key mapping"], ["step kinds are"], W)
step("step-list.yaml", "§[wait, estop]", "WrongType", "steps[1]", ["one-key mapping"], ["one-key mapping"], W)

# Unknown keys at every level.
U = "unknown-key"
whole_checks("unknown-key-checks.yaml", "  §strokes: {}\n", "UnknownKey", "checks.strokes",
             ["unknown key `strokes`"], ["did you mean `stroke`?"], U)
whole_checks("unknown-key-joint-limits.yaml", "  joint_limits: { §tolerance: 1 }\n", "UnknownKey",
             "checks.joint_limits.tolerance", ["unknown key `tolerance`"], ["did you mean `tolerance_deg`?"], U)
whole_checks("unknown-key-finger.yaml", "  joint_limits:\n    left: { §theta4_deg: [0, 1] }\n", "UnknownKey",
             "checks.joint_limits.left.theta4_deg", ["unknown key `theta4_deg`"], ["`theta1_deg`"], U)
whole_checks("unknown-key-finger-name.yaml", "  joint_limits:\n    §thumb: {}\n", "UnknownKey",
             "checks.joint_limits.thumb", ["unknown key `thumb`"], ["`middle`"], U)
whole_checks("unknown-key-stroke.yaml", "  stroke: { §max: 8 }\n", "UnknownKey", "checks.stroke.max",
             ["unknown key `max`"], ["did you mean `max_mm`?"], U)
whole_checks("unknown-key-interference.yaml", "  interference: { §min_clearance_mm: 1 }\n", "UnknownKey",
             "checks.interference.min_clearance_mm", ["unknown key"], ["min_finger_clearance_mm"], U)
whole_checks("unknown-key-cycle-time.yaml", "  cycle_time: { §tolerance: 10 }\n", "UnknownKey",
             "checks.cycle_time.tolerance", ["unknown key `tolerance`"], ["tolerance_pct"], U)
whole_checks("unknown-key-bus-health.yaml", "  bus_health: { §max_errors: 1 }\n", "UnknownKey",
             "checks.bus_health.max_errors", ["unknown key `max_errors`"], ["max_error_frames"], U)
whole_checks("unknown-key-faults.yaml", "  faults: { §allow: [] }\n", "UnknownKey", "checks.faults.allow",
             ["unknown key `allow`"], ["did you mean `allowed`?"], U)
whole_checks("unknown-key-fault-match.yaml", "  faults:\n    allowed:\n      - { code: Stall, §boards: servo }\n",
             "UnknownKey", "checks.faults.allowed[0].boards", ["unknown key `boards`"], ["did you mean `board`?"], U)
for kind, body in [
    ("enable", "enable: { servo: true, §motor: true }"), ("insert", "insert: { depth_mm: 100, within_s: 2, §depth: 1 }"),
    ("rotate", "rotate: { theta1_deg: 10, within_s: 2, §theta: 1 }"), ("grasp", "grasp: { stroke_mm: 1, within_s: 2, §speed: 1 }"),
    ("release", "release: { within_s: 2, §stroke_mm: 0 }"), ("retract", "retract: { within_s: 2, §speed: 9 }"),
    ("expect", "expect: { signal: stroke_mm, within_s: 1, below: 3, §for_s: 1 }"),
    ("hold", "hold: { for_s: 1, signal: stroke_mm, below: 3, §within_s: 1 }"), ("wait", "wait: { for_s: 1, §until: 2 }"),
    ("estop", "estop: { §now: true }"), ("inject", "inject: { fault: tendon_break, §at_s: 1 }"),
    ("expect_fault", "expect_fault: { board: servo, code: Stall, within_s: 1, §active: true }"),
    ("clear_fault", "clear_fault: { fault: servo_stall, §at_s: 1 }"),
]:
    key = body.split("§")[1].split(":")[0]
    step(f"unknown-key-{kind.replace('_', '-')}.yaml", body, "UnknownKey", f"steps[1].{kind}.{key}",
         [f"unknown key `{key}`"], ["allowed keys here"], U)
step("unknown-key-until.yaml", "grasp: { until: { signal: stroke_mm, above: 5, §value: 2 }, within_s: 2 }",
     "UnknownKey", "steps[1].grasp.until.value", ["unknown key `value`"], ["`below`, `above`"], U)
step("unknown-key-step-checks.yaml", "wait: { for_s: 1, checks: { §timing: {} } }", "UnknownKey",
     "steps[1].wait.checks.timing", ["unknown key `timing`"], ["allowed keys here"], U)
steps("unknown-key-expected-failure.yaml",
      "steps:\n  - wait: { for_s: 1 }\nexpected_failure: { check: stroke, §reason: x }\n", "UnknownKey",
      "expected_failure.reason", ["unknown key `reason`"], ["`check`, `checks`, `signal`, `step`"], U)
steps("unknown-step-kind-typo.yaml", "steps:\n  - §wiat: { for_s: 1 }\n", "UnknownStep", "steps[0].wiat",
      ["unknown step kind `wiat`"], ["did you mean `wait`?"], U)
steps("unknown-check-name.yaml", "steps:\n  - wait: { for_s: 1 }\nexpected_failure: { check: §timing }\n",
      "WrongType", "expected_failure.check", ["unknown value `timing`"], ["`cycle_time`"], U)

# Missing keys.
M = "missing-key"
case("missing-name.yaml", "§description: No name.\ncarcass: cherry-valley-duck\nsteps:\n  - wait: { for_s: 1 }\n",
     "MissingKey", "", ["missing key `name`"], ["add `name: …`"], M)
case("missing-carcass.yaml", "§name: corpus-case\ndescription: No carcass.\nsteps:\n  - wait: { for_s: 1 }\n",
     "MissingKey", "", ["missing key `carcass`"], ["add `carcass: …`"], M)
case("missing-steps.yaml", "§name: corpus-case\ndescription: No steps.\ncarcass: cherry-valley-duck\n",
     "MissingKey", "", ["missing key `steps`"], ["add `steps: …`"], M)
step("missing-signal.yaml", "expect: §{ within_s: 1, below: 3 }", "MissingKey", "steps[1].expect",
     ["missing key `signal`"], ["add `signal: …`"], M)
step("missing-for-s.yaml", "wait: §{}", "MissingKey", "steps[1].wait", ["missing key `for_s`"], ["add `for_s: …`"], M)
step("missing-fault.yaml", "inject: §{}", "MissingKey", "steps[1].inject", ["missing key `fault`"], ["add `fault: …`"], M)
step("missing-code.yaml", "expect_fault: §{ board: servo, within_s: 1 }", "MissingKey", "steps[1].expect_fault",
     ["missing key `code`"], ["add `code: …`"], M)
steps("missing-check.yaml", "steps:\n  - wait: { for_s: 1 }\nexpected_failure: §{ signal: stroke_mm }\n",
      "Contradiction", "expected_failure", ["exactly one of `check` and `checks`"], ["checks: [grip, interference]"], M)

# YAML itself: tabs, duplicates, documents, tags, encodings, line ends.
L = "yaml"
case("tab-indent.yaml", HEAD + "steps:\n\t§- wait: { for_s: 1 }\n", "Syntax", "", ["tabs"], ["spaces, not tabs"], L)
case("tab-in-mapping.yaml", HEAD + "checks:\n  stroke:\n\t§max_mm: 8\nsteps:\n  - wait: { for_s: 1 }\n", "Syntax", "",
     ["tab"], ["spaces, not tabs"], L)
case("duplicate-top-level-key.yaml", HEAD + "steps:\n  - wait: { for_s: 1 }\n§name: other\n", "Syntax", "name",
     ["duplicate key `name`"], ["only once"], L)
whole_checks("duplicate-check-key.yaml", "  stroke: { max_mm: 8 }\n  §stroke: { max_mm: 9 }\n", "Syntax",
             "checks.stroke", ["duplicate key `stroke`"], ["only once"], L)
step("duplicate-step-key.yaml", "grasp: { stroke_mm: 5, within_s: 2, §stroke_mm: 6 }", "Syntax",
     "steps[1].grasp.stroke_mm", ["duplicate key `stroke_mm`"], ["only once"], L)
case("empty-file.yaml", "§", "MissingKey", "", ["this file has none"], ["start with `name:`"], L)
case("only-comment.yaml", "# nothing here\n§", "MissingKey", "", ["this file has none"], ["start with"], L)
case("scalar-document.yaml", "§just text\n", "MissingKey", "", ["this file has none"], ["start with"], L)
case("list-document.yaml", "§- wait: { for_s: 1 }\n", "MissingKey", "", ["this file has a list"], ["start with"], L)
case("two-documents.yaml", HEAD + "steps:\n  - wait: { for_s: 1 }\n§---\nname: second\n", "TooLarge", "",
     ["2 YAML documents"], [], L)
case("bom-at-start-is-fine.yaml", "\ufeff" + HEAD + "steps:\n  - wait: { for_s: 1 }\n", cls=L)
case("bom-inside.yaml", HEAD + "steps:\n  - §\ufeffwait: { for_s: 1 }\n", "Syntax", "", ["BOM"],
     ["byte-order mark"], L)
case("not-utf8-latin1.yaml", (HEAD.replace("One mistake", "Caf\xe9 mistake")).encode("latin-1")
     + b"steps:\n  - wait: { for_s: 1 }\n", "Encoding", "", ["byte 34 (0xe9) is not UTF-8"], ["save the file as UTF-8"], L,
     at=(2, 17))
case("not-utf8-bytes.yaml", HEAD.encode() + b"steps:\n  - wait: { for_s: \xff\xfe }\n", "Encoding", "",
     ["(0xff) is not UTF-8"], ["UTF-8"], L, at=(5, 20))
case("utf16.yaml", ("\ufeff" + HEAD + "steps:\n  - wait: { for_s: 1 }\n").encode("utf-16-le"), "Encoding", "",
     ["the file is UTF-16, not UTF-8"], ["UTF-8"], L, at=(1, 1))
case("crlf-is-fine.yaml", (HEAD + "steps:\n  - wait: { for_s: 1 }\n").replace("\n", "\r\n"), cls=L)
case("crlf-error.yaml", (HEAD + "steps:\n  - wait: { for_s: 1, §bad: 2 }\n").replace("\n", "\r\n"), "UnknownKey",
     "steps[0].wait.bad", ["unknown key `bad`"], ["allowed keys here"], L)
case("merge-key.yaml", HEAD + "§<<: { seed: 3 }\nsteps:\n  - wait: { for_s: 1 }\n", "Syntax", "<<",
     ["merge keys (`<<`) are not supported"], ["YAML 1.1"], L)
case("local-tag.yaml", HEAD + "steps:\n  - !wait §{ for_s: 1 }\n", "Syntax", "steps[0]",
     ["tag `!wait` is not supported"], ["drop the tag"], L)
case("unknown-anchor.yaml", HEAD + "steps:\n  - wait: §*nowhere\n", "Syntax", "", ["unknown anchor"], [], L)
case("unclosed-quote.yaml", HEAD + "steps:\n  - wait: { for_s: 1 }\ndescription: §\"open\n", "Syntax", "",
     ["unclosed quote"], ["quote opened here is not closed"], L)
case("unclosed-flow.yaml", HEAD + "steps: §[ { wait: { for_s: 1 } }\n", "Syntax", "", ["unclosed bracket"], [], L)


def locate(text):
    """The text without its mark, and the mark's line and column (0, 0 when unmarked)."""
    at = text.find(MARK)
    if at < 0:
        return text, 0, 0
    before = text[:at]
    line = before.count("\n") + 1
    column = len(before) - (before.rfind("\n") + 1) + 1
    return text[:at] + text[at + 1:], line, column


def main():
    files = HERE / "files"
    files.mkdir(exist_ok=True)
    for old in files.iterdir():
        old.unlink()
    manifest = []
    seen = set()
    for c in CASES:
        assert c["file"] not in seen, c["file"]
        seen.add(c["file"])
        text, line, column = (c["text"], 0, 0) if isinstance(c["text"], bytes) else locate(c["text"])
        if c["at"]:
            line, column = c["at"]
        data = text if isinstance(text, bytes) else text.encode()
        if isinstance(c["text"], str) and "\r\n" in c["text"]:
            data = text.encode()
        (files / c["file"]).write_bytes(data)
        entry = {k: c[k] for k in ("file", "cls", "kind")}
        if c["kind"] != "Ok":
            entry.update(line=line, column=column, key_path=c["path"], message=c["msg"], hint=c["hint"])
        manifest.append(entry)
    (HERE / "manifest.json").write_text(json.dumps(manifest, indent=1, ensure_ascii=False) + "\n")
    print(f"{len(manifest)} cases")


if __name__ == "__main__":
    main()
