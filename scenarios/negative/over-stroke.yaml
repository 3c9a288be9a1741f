# yaml-language-server: $schema=../scenario.schema.json
name: over-stroke
description: >
  Reeling the tendon to 9.0 mm (still short of the 9.35 mm full bend, so the twin can reach it)
  past a stroke bound tightened to 8.0 mm must fail the stroke check: the check watches the
  stroke itself, not the step that commands it.
carcass: cherry-valley-duck
timeout_s: 12
checks:
  stroke: { max_mm: 8.0 }
steps:
  - enable: {}
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 1.5 }
  - grasp: { stroke_mm: 9.0, speed_mm_s: 15, within_s: 2 }
  - wait: { for_s: 0.3 }
expected_failure:
  check: stroke
  signal: stroke_mm
