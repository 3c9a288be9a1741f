# yaml-language-server: $schema=../scenario.schema.json
name: estop-mid-grasp
description: >
  An emergency stop during the grasp must put every drive board into EStop within 0.2 s; the
  servo loses its torque, so the springs return the fingers to rest instead of crushing on.
  Passes through expect_fault.
carcass: cherry-valley-duck
timeout_s: 12
checks:
  # Once the servo is cut the springs back-drive the free roller at ~50 mm/s and it runs on
  # past 0 (paying out slack) until its friction or the reel end (-5 mm) stops it: that is
  # the intended safe reaction, not a commanded stroke.
  stroke: { min_mm: -5.5, max_rate_mm_s: 100 }
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  # Start the grasp to 7.5 mm and stop 0.3 s in, at about 3 mm.
  - grasp: { stroke_mm: 7.5, speed_mm_s: 10, no_wait: true }
  - wait: { for_s: 0.3 }
  - estop: {}
  - expect_fault: { board: servo, code: EStop, within_s: 0.2 }
  - expect_fault: { board: gear, code: EStop, within_s: 0.2 }
  - expect_fault: { board: stage, code: EStop, within_s: 0.2 }
  - expect: { signal: middle.theta2_deg, within_s: 1.5, value: 100, tolerance: 1 }
  - hold: { for_s: 0.3, signal: stroke_mm, below: 0.5 }
