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
  # Rotate 60°, close the middle knuckles on their chamfers, in to the viscera's top.
  - use: { file: sequences/insertion-posture.yaml, with: { depth_mm: 180 } }
  - expect: { signal: stage.depth_mm, within_s: 0.5, value: 180, tolerance: 1 }
  - hold: { for_s: 0.2, signal: left.theta1_deg, value: 60, tolerance: 1 }
  - hold: { for_s: 0.2, signal: right.theta1_deg, value: -60, tolerance: 1 }
  - retract: { depth_mm: 0, speed_mm_s: 120, within_s: 3 }
  - expect: { signal: stage.depth_mm, within_s: 0.5, below: 1 }
