# yaml-language-server: $schema=../scenario.schema.json
name: spread-in-vent
description: >
  Spreading the side fingers while they are still inside the 35 mm vent must fail the
  interference check: the finger axes sit about 38 mm from the hand axis when spread, more than
  the vent's 17.5 mm half width, which is why the fingers enter side by side.
carcass: cherry-valley-duck
timeout_s: 10
steps:
  - enable: {}
  # 20 mm deep: the knuckles are in the vent, well short of the 73 mm cavity.
  - insert: { depth_mm: 20, speed_mm_s: 60, within_s: 2 }
  - rotate: { theta1_deg: 60, speed_deg_s: 45, within_s: 3 }
expected_failure:
  check: interference
  signal: clearance.carcass_mm
