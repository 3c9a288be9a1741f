# yaml-language-server: $schema=../scenario.schema.json
name: over-rotation
description: >
  Rotating the side fingers to 100 deg, past Table 1's theta1 limit of 90 deg, must fail the
  joint-limit check on the left finger (which turns to +theta1).
carcass: cherry-valley-duck
timeout_s: 12
checks:
  # A gear board that flags the out-of-range target must not mask the joint-limit failure.
  faults:
    allowed:
      - { board: gear, code: Limit }
      - { board: gear, code: CommandInvalid }
steps:
  - enable: {}
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - rotate: { theta1_deg: 100, speed_deg_s: 90, within_s: 2 }
  - wait: { for_s: 0.5 }
expected_failure:
  check: joint_limits
  signal: left.theta1_deg
