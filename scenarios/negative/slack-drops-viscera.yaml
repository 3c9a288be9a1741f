# yaml-language-server: $schema=../scenario.schema.json
name: slack-drops-viscera
description: >
  The viscera of full-cycle, held with 12 N, and 3 mm of slack injected into the tendon halfway
  out: the tendon goes loose (TendonSlack is allowed here), the springs open the fingers and
  the grip falls to nothing, so the held viscera are dropped. The grip check must fail on
  viscera.grip_n during the retraction.
carcass: cherry-valley-duck
seed: 1
timeout_s: 30
checks:
  faults: { allowed: [{ board: servo, code: TendonSlack }] }
  # The retraction does not wait (the slack comes during it): the vent cut's stretch around
  # the viscera is allowed for the whole run, as full-cycle allows it on its way out.
  interference: { min_carcass_clearance_mm: -40 }
  # ... and the vent ring's squeeze on the closed fingers, as full-cycle allows it. Held
  # means at least 4 N here: a third of the 12 N grasp. With the tendon slack the opened
  # fingers still brush the pack at ~0.75 N each (their rest posture touches its flank),
  # which the 1 N default would count as a hold.
  grip: { max_squeeze_n: 20, min_hold_n: 4 }
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  - insert: { depth_mm: 170, speed_mm_s: 120, within_s: 3 }
  - release: { speed_mm_s: 35, within_s: 1 }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 2 }
  - insert: { depth_mm: 230, speed_mm_s: 100, within_s: 2 }
  - grasp: { until: { signal: viscera.grip_n, above: 12 }, speed_mm_s: 5, within_s: 2 }
  - hold: { for_s: 0.3, signal: viscera.held, value: 1, tolerance: 0.5 }
  # 230 mm at 60 mm/s: about halfway out after 2 s.
  - retract:
      depth_mm: 0
      speed_mm_s: 60
      no_wait: true
  - wait: { for_s: 2 }
  - inject: { fault: tendon_slack, extra_mm: 3 }
  - wait: { for_s: 2 }
expected_failure:
  check: grip
  signal: viscera.grip_n
