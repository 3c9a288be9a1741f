# yaml-language-server: $schema=../scenario.schema.json
name: spread-in-vent
description: >
  Turning the side fingers out of the side-by-side posture while the hand is still in the
  35 mm vent must fail the interference check: only side by side (60°) with the middle
  knuckles closed does the hand fit the vent.
carcass: cherry-valley-duck
timeout_s: 8
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  # 40 mm deep: the knuckles are in the vent, short of the 73 mm cavity.
  - insert: { depth_mm: 40, speed_mm_s: 60, within_s: 2 }
  - rotate: { theta1_deg: 20, speed_deg_s: 45, within_s: 3 }
expected_failure:
  check: interference
