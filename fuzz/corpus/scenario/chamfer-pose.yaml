# yaml-language-server: $schema=scenario.schema.json
name: chamfer-pose
description: >
  The paper's chosen chamfer pose (Table 2 group 10: beta = 10°, theta2 = 3°, theta3 = 35° of
  inclination, D-H theta2 = 87°, theta3 = -35°) reached by reeling until the middle finger's
  distal knuckle is at -35°. The twin's chamfer stops are Table 1's (group 14: theta2 86°), so
  theta2 sits on its 86° stop; eq. 3 at (4°, 35°) gives 1.50 + 7.09 = 8.59 mm of tendon.
carcass: cherry-valley-duck
timeout_s: 12
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - grasp: { until: { signal: middle.theta3_deg, below: -35 }, speed_mm_s: 10, within_s: 2 }
  - expect: { signal: middle.theta2_deg, within_s: 0.2, value: 86, tolerance: 0.5 }
  - hold: { for_s: 0.3, signal: stroke_mm, between: [8.3, 8.9] }
  - hold: { for_s: 0.2, signal: middle.theta3_deg, between: [-36, -34] }
  - retract:
      depth_mm: 0
      speed_mm_s: 120
      within_s: 3
      checks:
        interference: { min_carcass_clearance_mm: -40 }
