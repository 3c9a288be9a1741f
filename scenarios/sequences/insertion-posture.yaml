# yaml-language-server: $schema=../sequence.schema.json
description: >
  The insertion posture (PAPER.md §2.4): side fingers turned to 60° so the three bending
  planes are parallel (side by side), middle knuckles closed onto their chamfer stops by
  2.1 mm of tendon so the hand passes the 35 mm vent, then the stage in to `depth_mm`.
parameters:
  depth_mm: 180
  # 180 mm at 120 mm/s is 1.5 s; 3 s leaves room for acceleration.
  within_s: 3
steps:
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  # Reeled briskly the middle knuckles reach their stops before the distal ones bend.
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  - insert: { depth_mm: $depth_mm, speed_mm_s: 120, within_s: $within_s }
