# yaml-language-server: $schema=scenario.schema.json
name: rotation
description: >
  Rotation posture alone: at depth, with the fingers opened to nearly straight (1.5 mm of
  tendon), the gear motor turns the side fingers from side by side (60°) to 0°, where the
  three bending planes meet on the hand axis around the viscera, and back. The spur pair makes
  the right finger the mirror of the left. The hand goes in to 170 mm, not 180: at 180 the
  fingertips touch the top of the viscera, and the contact would change the rotation.
carcass: cherry-valley-duck
timeout_s: 12
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  - insert: { depth_mm: 170, speed_mm_s: 120, within_s: 3 }
  - grasp: { stroke_mm: 1.5, speed_mm_s: 10, within_s: 1 }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 2 }
  - expect: { signal: left.theta1_deg, within_s: 0.2, value: 0, tolerance: 1 }
  - expect: { signal: right.theta1_deg, within_s: 0.2, value: 0, tolerance: 1 }
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - expect: { signal: right.theta1_deg, within_s: 0.2, value: -60, tolerance: 1 }
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  - retract: { depth_mm: 0, speed_mm_s: 120, within_s: 3 }
