# yaml-language-server: $schema=scenario.schema.json
name: rotation
description: >
  Rotation posture alone: at depth the spur gears turn the two side fingers in opposite
  directions to theta1 = +60 / -60 deg, spreading the three fingers around the viscera, and back
  to side by side before the stage retracts.
carcass: cherry-valley-duck
timeout_s: 12
steps:
  - enable: {}
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  # 60 deg at 90 deg/s is 0.67 s.
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 1.5 }
  - expect: { signal: left.theta1_deg, within_s: 0.5, value: 60, tolerance: 1 }
  # External mesh: the right finger turns the other way.
  - expect: { signal: right.theta1_deg, within_s: 0.5, value: -60, tolerance: 1 }
  - hold: { for_s: 0.3, signal: left.theta1_deg, between: [59, 61] }
  # The tendon is not touched while rotating.
  - hold: { for_s: 0.1, signal: stroke_mm, between: [-0.3, 0.3] }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 1.5 }
  - expect: { signal: left.theta1_deg, within_s: 0.5, value: 0, tolerance: 1 }
  - retract: { speed_mm_s: 120, within_s: 3 }
