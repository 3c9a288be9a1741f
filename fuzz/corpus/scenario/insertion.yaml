# yaml-language-server: $schema=scenario.schema.json
name: insertion
description: >
  Insertion posture alone: side fingers turned to 60° so the three bending planes are parallel
  (side by side), middle knuckles closed onto their chamfer stops by 2.1 mm of tendon, then the
  stage carries the hand 180 mm through the 35 mm vent to the top of the viscera and back out
  without touching the carcass (the twin's geometry leaves about 0.5 mm at the vent rim).
carcass: cherry-valley-duck
timeout_s: 10
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  # Reeled briskly the middle knuckles reach their stops before the distal ones bend.
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  # 180 mm at 120 mm/s is 1.5 s; 3 s leaves room for acceleration.
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - expect: { signal: stage.depth_mm, within_s: 0.5, value: 180, tolerance: 1 }
  - hold: { for_s: 0.2, signal: left.theta1_deg, value: 60, tolerance: 1 }
  - hold: { for_s: 0.2, signal: right.theta1_deg, value: -60, tolerance: 1 }
  - retract: { depth_mm: 0, speed_mm_s: 120, within_s: 3 }
  - expect: { signal: stage.depth_mm, within_s: 0.5, below: 1 }
