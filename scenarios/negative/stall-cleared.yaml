# yaml-language-server: $schema=../scenario.schema.json
name: stall-cleared
description: >
  A servo stall mid-grasp that goes away again. The jammed roller holds the stroke, the servo
  board reports Stall after 0.2 s at full current without motion and cuts the servo. Clearing
  the jam does not clear the board: its Stall stays latched and the springs back-drive the
  freed roller, opening the fingers. The harness's ordinary reset (enable: FaultReset, then
  Enable) brings the servo back, and a full grasp and release succeed. Passes through
  expect_fault.
carcass: cherry-valley-duck
timeout_s: 15
checks:
  # The cut servo's roller, once free, is back-driven by the springs at ~50 mm/s past 0
  # (paying out slack) until the reel end: the safe reaction, as in estop-mid-grasp.
  stroke: { min_mm: -5.5, max_rate_mm_s: 100 }
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  # Start the grasp to 7.5 mm and jam the roller 0.2 s in.
  - grasp: { stroke_mm: 7.5, speed_mm_s: 15, no_wait: true }
  - wait: { for_s: 0.2 }
  - inject: { fault: servo_stall }
  - expect_fault: { board: servo, code: Stall, within_s: 0.5 }
  - hold: { for_s: 0.2, signal: stroke_mm, between: [1, 4], name: jammed }
  - clear_fault: { fault: servo_stall }
  # The board still latches its Stall: nothing holds the tendon, the springs open the hand.
  - expect: { signal: middle.theta2_deg, within_s: 1.5, value: 100, tolerance: 1 }
  - enable: { name: reset }
  - grasp: { stroke_mm: 7.5, speed_mm_s: 15, within_s: 2 }
  - expect: { signal: middle.theta2_deg, within_s: 0.2, value: 86, tolerance: 0.5 }
  - release: { speed_mm_s: 20, within_s: 2 }
  - expect: { signal: middle.theta2_deg, within_s: 1, value: 100, tolerance: 0.5 }
