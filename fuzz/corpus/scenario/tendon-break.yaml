# yaml-language-server: $schema=../scenario.schema.json
name: tendon-break
description: >
  A tendon breaking mid-grasp: the servo board loses the spring load at once and reports
  TendonSlack within 0.5 s (at this stroke a broken and a slack tendon look alike); nothing
  holds the fingers, so the springs return them to rest. Reeling on past full bend with no load
  then makes the board report TendonBreak. Passes through expect_fault.
carcass: cherry-valley-duck
timeout_s: 12
checks:
  # A broken tendon lets the roller run on past full bend: the stroke bound is the board's
  # reel travel here, the scenario is about the fault reports.
  stroke: { max_mm: 12.5 }
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  # Start the grasp to 7.5 mm and break the tendon 0.3 s in, at about 4.5 mm.
  - grasp: { stroke_mm: 7.5, speed_mm_s: 15, no_wait: true }
  - wait: { for_s: 0.3 }
  - inject: { fault: tendon_break }
  - expect_fault: { board: servo, code: TendonSlack, within_s: 0.5 }
  - expect: { signal: middle.theta3_deg, within_s: 1, value: 0, tolerance: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 1, value: 100, tolerance: 1 }
  - expect: { signal: left.theta3_deg, within_s: 1, value: 0, tolerance: 1 }
  # 12 mm is past full bend (9.35 mm) plus the board's 2 mm over-travel margin.
  - grasp: { stroke_mm: 12, speed_mm_s: 15, no_wait: true }
  - expect_fault: { board: servo, code: TendonBreak, within_s: 1 }
