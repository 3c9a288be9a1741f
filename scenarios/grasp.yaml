# yaml-language-server: $schema=scenario.schema.json
name: grasp
description: >
  Grasp posture alone: with the fingers spread at depth, the servo reels the tendon to 7.5 mm of
  its ~9.4 mm travel (eq. 3), all knuckles bend together against the springs, and the stroke
  holds steady without exceeding its rate limit.
carcass: cherry-valley-duck
timeout_s: 12
steps:
  - enable: {}
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 1.5 }
  # 7.5 mm at 15 mm/s is 0.5 s.
  - grasp: { stroke_mm: 7.5, speed_mm_s: 15, within_s: 2 }
  - expect: { signal: stroke_mm, within_s: 0.5, value: 7.5, tolerance: 0.2 }
  - hold: { for_s: 0.3, signal: stroke_mm, between: [7.0, 8.0] }
  # Bent inward from the rest posture (theta2 = 100, theta3 = 0) on every finger.
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 95 }
  - expect: { signal: middle.theta3_deg, within_s: 0.5, below: -10 }
  - expect: { signal: left.theta3_deg, within_s: 0.5, below: -10 }
  - expect: { signal: right.theta3_deg, within_s: 0.5, below: -10 }
  - release: { speed_mm_s: 20, within_s: 2 }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 1.5 }
  - retract: { speed_mm_s: 120, within_s: 3 }
