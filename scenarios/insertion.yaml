# yaml-language-server: $schema=scenario.schema.json
name: insertion
description: >
  Insertion posture alone: the stage carries the fingers, side by side in the rest posture,
  180 mm through the 35 mm vent to the top of the viscera and back out, without touching the
  carcass and without the side fingers turning.
carcass: cherry-valley-duck
timeout_s: 10
steps:
  - enable: {}
  # 180 mm at 120 mm/s is 1.5 s; 3 s leaves room for acceleration.
  - insert:
      depth_mm: 180
      speed_mm_s: 120
      within_s: 3
      # Entering the vent is where a finger would scrape the carcass: demand 1 mm margin.
      checks:
        interference: { min_carcass_clearance_mm: 1.0 }
  - expect: { signal: stage.depth_mm, within_s: 0.5, value: 180, tolerance: 1 }
  # Side by side: theta1 stays at 0, rest posture theta2 = 100 (10 deg outward), theta3 = 0.
  - hold: { for_s: 0.2, signal: left.theta1_deg, between: [-1, 1] }
  - hold: { for_s: 0.2, signal: right.theta1_deg, between: [-1, 1] }
  - hold: { for_s: 0.2, signal: middle.theta2_deg, value: 100, tolerance: 1 }
  - retract: { speed_mm_s: 120, within_s: 3 }
  - expect: { signal: stage.depth_mm, within_s: 0.5, below: 1 }
