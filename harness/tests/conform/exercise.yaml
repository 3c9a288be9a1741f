# yaml-language-server: $schema=../../../scenarios/scenario.schema.json
name: conform-exercise
description: >
  A bench exercise for conformance and calibration: every drive moves on its own, both
  ways, at its speed limit and into its target (where the position loops show), with the
  contact model off (an empty rig, no carcass to touch). Interference is not checked: the
  rig has no carcass, and the check is not what this exercises.
carcass: { preset: cherry-valley-duck, empty: true }
twin: { sim.contact: false }
seed: 1
timeout_s: 20
checks:
  interference: { enabled: false }
steps:
  - enable: {}
  - grasp: { stroke_mm: 6, speed_mm_s: 30, within_s: 1.5 }
  - wait: { for_s: 0.2 }
  - release: { speed_mm_s: 30, within_s: 1.5 }
  - rotate: { theta1_deg: 45, speed_deg_s: 120, within_s: 1.5 }
  - wait: { for_s: 0.2 }
  - rotate: { theta1_deg: 0, speed_deg_s: 120, within_s: 1.5 }
  - insert: { depth_mm: 60, speed_mm_s: 100, within_s: 1.5 }
  - wait: { for_s: 0.2 }
  - retract: { depth_mm: 0, speed_mm_s: 100, within_s: 1.5 }
