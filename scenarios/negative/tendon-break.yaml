# yaml-language-server: $schema=../scenario.schema.json
name: tendon-break
description: >
  A tendon breaking mid-grasp must be reported by the servo board as TendonBreak within 0.5 s,
  and with nothing holding them the springs must return the fingers to the rest posture
  (theta2 = 100 deg, theta3 = 0). Passes through expect_fault.
carcass: cherry-valley-duck
timeout_s: 12
checks:
  # The servo may see the tension vanish as slack first.
  faults:
    allowed:
      - { board: servo, code: TendonSlack }
steps:
  - enable: {}
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 1.5 }
  # Start the grasp to 7.5 mm and break the tendon 0.3 s in, at about 4.5 mm.
  - grasp: { stroke_mm: 7.5, speed_mm_s: 15, no_wait: true }
  - wait: { for_s: 0.3 }
  - inject: { fault: tendon_break }
  - expect_fault: { board: servo, code: TendonBreak, within_s: 0.5 }
  - expect: { signal: middle.theta3_deg, within_s: 1, value: 0, tolerance: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 1, value: 100, tolerance: 1 }
  - expect: { signal: left.theta3_deg, within_s: 1, value: 0, tolerance: 1 }
