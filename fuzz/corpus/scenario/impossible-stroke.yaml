name: bad
description: A deliberately broken scenario for the error tests.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - insert: { depth_mm: 180, within_s: 3 }
  - grasp: { stroke_mm: 500, speed_mm_s: 15, within_s: 2 }
