# yaml-language-server: $schema=../scenario.schema.json
name: over-stroke
description: >
  With the stroke bound tightened to 8.0 mm, reeling 9.0 mm of tendon (short of the 9.35 mm
  full bend, so the servo really gets there) must fail the stroke check.
carcass: cherry-valley-duck
timeout_s: 8
checks:
  stroke: { max_mm: 8.0 }
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - grasp: { stroke_mm: 9.0, speed_mm_s: 15, within_s: 2 }
expected_failure:
  check: stroke
  signal: stroke_mm
