# yaml-language-server: $schema=scenario.schema.json
name: full-cycle
description: >
  One working cycle of the cell (PAPER.md §2.4) with the twin's contact model: side fingers
  turned to 60° so the three bending planes are parallel (side by side), middle knuckles
  closed onto their chamfer stops (2.1 mm of tendon) so the hand passes the 35 mm vent,
  insertion to 170 mm, just above the viscera (at 180 the tips would touch them). There the
  tendon is let go, the springs splay the fingers, the side fingers turn to 0° and the hand
  goes on to 230 mm, the fingertips 50 mm down the viscera's flank; a force-controlled grasp
  reels in until the grip is 12 N (less lets the viscera slip out at 60 mm/s), the viscera are held, and the retraction pulls them out
  (the connective tissue tears at 3 N) past the vent, where the hand lets go. Every
  whole-run check at its default, the grip check among them.
carcass: cherry-valley-duck
seed: 1
timeout_s: 30
steps:
  - enable: {}
  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }
  - expect: { signal: right.theta1_deg, within_s: 0.2, value: -60, tolerance: 1 }
  # Reeled briskly the middle knuckles reach their stops before the distal ones bend.
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  - insert: { depth_mm: 170, speed_mm_s: 120, within_s: 3 }
  # Open: the springs splay the fingers until their tips rest on the cavity wall (soft
  # tissue; the twin models that contact), then the grasp posture (bending planes on the
  # axis) and down the viscera's flank. The tips may press into the wall by up to 2 mm
  # until the grasp has closed them around the viscera.
  - release:
      speed_mm_s: 35
      within_s: 1
      checks: &on-the-wall
        interference: { min_carcass_clearance_mm: -2 }
  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 2, checks: *on-the-wall }
  - insert: { depth_mm: 230, speed_mm_s: 100, within_s: 2, checks: *on-the-wall }
  # Contact comes at about 1 mm of tendon; reel slowly until the fingers press with 12 N.
  - grasp:
      until: { signal: viscera.grip_n, above: 12 }
      speed_mm_s: 5
      within_s: 2
      checks: *on-the-wall
  - hold: { for_s: 0.3, signal: viscera.held, value: 1, tolerance: 0.5, checks: *on-the-wall }
  # Pull the viscera out whole, still grasped (PAPER.md §1.1), then let go outside. The
  # 73 mm-wide viscera and the fingers around them stretch the 35 mm vent cut on the way
  # out: the carcass clearance is not a limit here, finger-finger clearance still is.
  - retract:
      depth_mm: 25
      speed_mm_s: 60
      within_s: 6
      # Passing the vent, the 73 mm-wide viscera and the closed fingers around them stretch
      # the 35 mm cut (carcass clearance down to -40 mm) and the ring squeezes the fingers onto
      # the pack: the grip peaks at ~19 N, over the 15 N default, until the hand lets go.
      checks: &through-the-vent
        interference: { min_carcass_clearance_mm: -40 }
        grip: { max_squeeze_n: 20 }
  # Still held, the pack's top out of the vent (~30 mm: viscera.depth_mm, the twin's truth;
  # harness/tests/suite_verdicts.rs checks it). The tips stay 25 mm inside the vent: the
  # stage cannot take them further out than depth 0, and where the rim lets go of the
  # knuckles at the vent plane the pack can slip (MODEL.md § Contact). Only measured signals
  # in the steps, so that the cycle runs on a bench too.
  - hold: { for_s: 0.2, signal: viscera.held, value: 1, tolerance: 0.5, checks: *through-the-vent }
  # Let go with the pack's top out of the vent, then take the open hand out. The gear stays
  # at 0: turning the side fingers with the pack's cap still between them would bring them
  # together (the next cycle starts with its own rotate).
  - release: { speed_mm_s: 20, within_s: 2, checks: *through-the-vent }
  - retract: { depth_mm: 0, speed_mm_s: 60, within_s: 2, checks: *through-the-vent }
