# yaml-language-server: $schema=scenario.schema.json
name: grasp
description: >
  Grasp posture alone: inserted side by side, the servo reels 7.5 mm of tendon: the middle
  knuckles sit on their chamfer stops (theta2 = 86°, Table 1) and the distal knuckles bend in
  to about -31° (eq. 3: 1.5 mm to straighten plus S_theta). The stroke must hold.
carcass: cherry-valley-duck
timeout_s: 12
steps:
  - enable: {}
  - use: sequences/insertion-posture.yaml
  - grasp: { stroke_mm: 7.5, speed_mm_s: 15, within_s: 2 }
  - hold: { for_s: 0.3, signal: stroke_mm, between: [7.3, 7.7] }
  - expect: { signal: middle.theta2_deg, within_s: 0.2, value: 86, tolerance: 0.5 }
  - expect: { signal: middle.theta3_deg, within_s: 0.2, between: [-34, -28] }
  - expect: { signal: left.theta3_deg, within_s: 0.2, between: [-34, -28] }
  # Out with the viscera: the vent cut stretches around them (see full-cycle).
  - retract:
      depth_mm: 0
      speed_mm_s: 120
      within_s: 3
      checks:
        interference: { min_carcass_clearance_mm: -40 }
