name: bad
description: A deliberately broken scenario for the error tests.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - insert:
      depth_mm: 180
      within_s: 3
      checks:
        interference: { min_finger_clearance_mm: -1 }
