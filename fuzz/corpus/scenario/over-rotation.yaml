# yaml-language-server: $schema=../scenario.schema.json
name: over-rotation
description: >
  This cell allows the side fingers at most ±65° (a tighter envelope than Table 1's ±90°,
  set in the scenario); turning them to 80° must fail the joint-limit check on the left finger,
  which turns to +theta1, and abort the run with an emergency stop.
carcass: cherry-valley-duck
timeout_s: 8
checks:
  joint_limits:
    left: { theta1_deg: [-65, 65] }
    right: { theta1_deg: [-65, 65] }
steps:
  - enable: {}
  - rotate: { theta1_deg: 80, speed_deg_s: 90, within_s: 2 }
  - wait: { for_s: 0.5 }
expected_failure:
  check: joint_limits
  signal: left.theta1_deg
