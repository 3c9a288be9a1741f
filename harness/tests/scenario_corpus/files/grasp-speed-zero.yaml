name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - grasp: { stroke_mm: 5, speed_mm_s: 0, within_s: 2 }
