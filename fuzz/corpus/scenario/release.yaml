# yaml-language-server: $schema=scenario.schema.json
name: release
description: >
  Release posture alone: from a 7.5 mm grasp outside the carcass, the servo pays the tendon out
  and the torsion springs (120° preload) return every finger to the outward-tilted rest posture
  (theta2 = 100°, theta3 = 0) and back-drive the roller to 0.
carcass: cherry-valley-duck
timeout_s: 10
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - grasp: { stroke_mm: 7.5, speed_mm_s: 15, within_s: 2 }
  - release: { speed_mm_s: 20, within_s: 2 }
  - expect: { signal: middle.theta2_deg, within_s: 1, value: 100, tolerance: 0.5 }
  - expect: { signal: middle.theta3_deg, within_s: 1, value: 0, tolerance: 0.5 }
  - expect: { signal: left.theta2_deg, within_s: 0.2, value: 100, tolerance: 0.5 }
  - expect: { signal: right.theta3_deg, within_s: 0.2, value: 0, tolerance: 0.5 }
  - hold: { for_s: 0.3, signal: stroke_mm, between: [-0.2, 0.2] }
