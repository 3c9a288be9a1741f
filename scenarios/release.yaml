# yaml-language-server: $schema=scenario.schema.json
name: release
description: >
  Release posture: from a grasp at 7.5 mm the servo lets the tendon out, and the torsion springs
  alone restore the outward-tilted rest posture (theta2 = 100 deg, theta3 = 0) on every finger.
carcass: cherry-valley-duck
timeout_s: 12
steps:
  - enable: {}
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 1.5 }
  - grasp: { stroke_mm: 7.5, speed_mm_s: 15, within_s: 2 }
  # 7.5 mm at 20 mm/s is 0.38 s.
  - release: { speed_mm_s: 20, within_s: 2 }
  - expect: { signal: stroke_mm, within_s: 0.5, between: [-0.5, 0.3] }
  - expect: { signal: middle.theta2_deg, within_s: 1, value: 100, tolerance: 1 }
  - expect: { signal: middle.theta3_deg, within_s: 1, value: 0, tolerance: 1 }
  - expect: { signal: left.theta3_deg, within_s: 1, value: 0, tolerance: 1 }
  - expect: { signal: right.theta3_deg, within_s: 1, value: 0, tolerance: 1 }
  - hold: { for_s: 0.3, signal: middle.theta2_deg, between: [99, 101] }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 1.5 }
  - retract: { speed_mm_s: 120, within_s: 3 }
