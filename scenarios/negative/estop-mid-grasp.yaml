# yaml-language-server: $schema=../scenario.schema.json
name: estop-mid-grasp
description: >
  An emergency stop during the grasp must put every drive board into EStop within 0.2 s, and
  the stroke must not run on past where it was stopped. Passes through expect_fault.
carcass: cherry-valley-duck
timeout_s: 12
steps:
  - enable: {}
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 1.5 }
  # Start the grasp to 7.5 mm and stop 0.3 s in, at about 3 mm.
  - grasp: { stroke_mm: 7.5, speed_mm_s: 10, no_wait: true }
  - wait: { for_s: 0.3 }
  - estop: {}
  - expect_fault: { board: servo, code: EStop, within_s: 0.2 }
  - expect_fault: { board: gear, code: EStop, within_s: 0.2 }
  - expect_fault: { board: stage, code: EStop, within_s: 0.2 }
  - hold: { for_s: 0.5, signal: stroke_mm, below: 4.0 }
