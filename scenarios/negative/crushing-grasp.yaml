# yaml-language-server: $schema=../scenario.schema.json
name: crushing-grasp
description: >
  A grasp reeled to the servo's stall instead of to a force: at its torque limit (about 1.5 mm
  of tendon, 2.5 A) the fingers press the viscera with about 17 N, more than the grip check's
  default 15 N squeeze limit. The grip check must fail on viscera.grip_n in the grasp.
carcass: cherry-valley-duck
seed: 1
timeout_s: 20
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  - insert: { depth_mm: 170, speed_mm_s: 120, within_s: 3 }
  # The splayed fingertips rest on the cavity wall until the grasp closes them (full-cycle).
  - release:
      speed_mm_s: 35
      within_s: 1
      checks: &on-the-wall
        interference: { min_carcass_clearance_mm: -2 }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 2, checks: *on-the-wall }
  - insert: { depth_mm: 230, speed_mm_s: 100, within_s: 2, checks: *on-the-wall }
  # Reel toward 4 mm: the servo stalls against the viscera long before (no deadline: it
  # never gets there).
  - grasp: { stroke_mm: 4, speed_mm_s: 5, no_wait: true, checks: *on-the-wall }
  # The grip passes 15 N about 0.5 s in, the servo stalls about 0.9 s in: stop between.
  - wait: { for_s: 0.7, checks: *on-the-wall }
expected_failure:
  check: grip
  signal: viscera.grip_n
