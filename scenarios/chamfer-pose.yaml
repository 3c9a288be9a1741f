# yaml-language-server: $schema=scenario.schema.json
name: chamfer-pose
description: >
  The paper's chosen chamfer pose (Table 2 group 10: beta = 10 deg, theta2 = 3 deg, theta3 = 35 deg
  inclination, i.e. D-H theta2 = 87 deg, theta3 = -35 deg) is reachable: reel in until the middle
  finger's distal knuckle reaches -35 deg, then the pose holds, at about 8.2 mm of stroke by
  eq. 3, without any knuckle interfering.
carcass: cherry-valley-duck
timeout_s: 15
steps:
  - enable: {}
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 1.5 }
  # Slow near the chamfer so the servo stops close to the threshold.
  - grasp:
      until: { signal: middle.theta3_deg, below: -35 }
      speed_mm_s: 10
      within_s: 3
  - expect: { signal: middle.theta2_deg, within_s: 0.5, value: 87, tolerance: 1 }
  - hold: { for_s: 0.3, signal: middle.theta3_deg, between: [-36.5, -34] }
  - hold: { for_s: 0.3, signal: stroke_mm, between: [7.6, 8.8] }
  - release: { speed_mm_s: 20, within_s: 2 }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 1.5 }
  - retract: { speed_mm_s: 120, within_s: 3 }
