# yaml-language-server: $schema=../scenario.schema.json
name: empty-cavity
description: >
  The force-controlled grasp of full-cycle in a carcass with no viscera (already
  eviscerated): nothing resists the fingers, the grip stays 0 N and the grasp's 1 s deadline
  passes (before the fingers, closing on nothing, would meet). The step check must fail, at the grasp.
carcass: { preset: cherry-valley-duck, empty: true }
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
  - grasp:
      until: { signal: viscera.grip_n, above: 5 }
      speed_mm_s: 5
      # 1 s: with nothing between them the fingers would meet after about 1.5 s.
      within_s: 1
      checks: *on-the-wall
expected_failure:
  check: step
