# yaml-language-server: $schema=../../../scenarios/scenario.schema.json
name: conform-exercise-6s
description: >
  The conformance exercise (exercise.yaml) played twice: a 6.7 s bench log for the
  conform and fit benches (harness/benches/conform.rs).
carcass: { preset: cherry-valley-duck, empty: true }
twin: { sim.contact: false }
seed: 1
timeout_s: 30
checks:
  interference: { enabled: false }
steps:
  - enable: {}
  - repeat:
      times: 2
      steps:
        - grasp: { stroke_mm: 6, speed_mm_s: 30, within_s: 1.5 }
        - wait: { for_s: 0.2 }
        - release: { speed_mm_s: 30, within_s: 1.5 }
        - rotate: { theta1_deg: 45, speed_deg_s: 120, within_s: 1.5 }
        - wait: { for_s: 0.2 }
        - rotate: { theta1_deg: 0, speed_deg_s: 120, within_s: 1.5 }
        - insert: { depth_mm: 60, speed_mm_s: 100, within_s: 1.5 }
        - wait: { for_s: 0.2 }
        - retract: { depth_mm: 0, speed_mm_s: 100, within_s: 1.5 }
