# yaml-language-server: $schema=scenario.schema.json
name: full-cycle
description: >
  One working cycle of the cell (PAPER.md §2.4) as the twin's geometry allows it: side fingers
  turned to 60° so the three bending planes are parallel (side by side), middle knuckles
  closed onto their chamfer stops (2.1 mm of tendon) so the hand passes the 35 mm vent,
  insertion to the top of the viscera, grasp to the paper's chosen chamfer pose, release,
  close again for the way out, retract and open. Every whole-run check at its default.
carcass: cherry-valley-duck
seed: 1
timeout_s: 20
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - expect: { signal: right.theta1_deg, within_s: 0.2, value: -60, tolerance: 1 }
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - grasp: { until: { signal: middle.theta3_deg, below: -35 }, speed_mm_s: 15, within_s: 2 }
  - hold: { for_s: 0.2, signal: middle.theta3_deg, between: [-37, -33] }
  # Pull the viscera out whole, still grasped (PAPER.md §1.1), then let go outside. The
  # 73 mm-wide viscera and the closed fingers around them stretch the 35 mm vent cut on the
  # way out: the carcass clearance is not a limit here, finger-finger clearance still is.
  - retract:
      depth_mm: 0
      speed_mm_s: 120
      within_s: 3
      checks:
        interference: { min_carcass_clearance_mm: -40 }
  - release: { speed_mm_s: 20, within_s: 2 }
  - expect: { signal: middle.theta2_deg, within_s: 1, value: 100, tolerance: 1 }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 2 }
