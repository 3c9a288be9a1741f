# yaml-language-server: $schema=../scenario.schema.json
name: weak-grip-slips
description: >
  A grasp stopped at 4 N of grip (full-cycle takes 12 N), then a fast retraction (120 mm/s):
  the connective tissue and the viscera's inertia hold them back harder than the weak grip's
  friction can pull, so they slip out of the fingers on the way out. The grip check must fail
  during the retraction (the grip dropping below 1 N while held; on the twin's truth also the
  slip past 10 mm).
carcass: cherry-valley-duck
seed: 1
timeout_s: 20
checks:
  # The retraction ends with the splayed fingers in the vent plane (the rounded tips 0.4 mm
  # into the rim): allowed for the whole run, so that the grip is the only failure.
  interference: { min_carcass_clearance_mm: -40 }
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  - insert: { depth_mm: 170, speed_mm_s: 120, within_s: 3 }
  # The splayed fingertips rest on the cavity wall until the grasp closes them (full-cycle).
  - release:
      speed_mm_s: 35
      within_s: 1
      checks: &on-the-wall
        interference: { min_carcass_clearance_mm: -2 }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 2, checks: *on-the-wall }
  - insert: { depth_mm: 230, speed_mm_s: 100, within_s: 2, checks: *on-the-wall }
  - grasp:
      until: { signal: viscera.grip_n, above: 4 }
      speed_mm_s: 5
      within_s: 2
      checks: *on-the-wall
  - retract:
      depth_mm: 0
      speed_mm_s: 120
      within_s: 4
      checks:
        interference: { min_carcass_clearance_mm: -40 }
expected_failure:
  check: grip
