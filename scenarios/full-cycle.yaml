# yaml-language-server: $schema=scenario.schema.json
name: full-cycle
description: >
  One working cycle of the cell (§2.4): insertion through the vent, rotation of the side fingers,
  grasp, release, back to side by side and retract, in about 6 s, with every whole-run check at
  its default (Table 1 joint limits, stroke -0.5...9.5 mm, no interference, cycle times and a
  healthy bus, no board fault).
carcass: cherry-valley-duck
seed: 1
timeout_s: 20
steps:
  - enable: {}
  - insert:
      depth_mm: 180
      speed_mm_s: 120
      within_s: 3
      checks:
        interference: { min_carcass_clearance_mm: 1.0 }
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  # The rotate step already waited for the gear; the angles must settle within a second.
  - expect: { signal: left.theta1_deg, within_s: 1, value: 60, tolerance: 1 }
  - expect: { signal: right.theta1_deg, within_s: 0.5, value: -60, tolerance: 1 }
  - grasp: { stroke_mm: 7.5, speed_mm_s: 15, within_s: 2 }
  - hold: { for_s: 0.2, signal: stroke_mm, between: [7.0, 8.0] }
  - wait: { for_s: 0.5 }
  - release: { speed_mm_s: 20, within_s: 2 }
  - expect: { signal: middle.theta2_deg, within_s: 1, value: 100, tolerance: 1 }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 2 }
  - retract: { speed_mm_s: 120, within_s: 3 }
  - expect: { signal: stage.depth_mm, within_s: 0.5, below: 1 }
