name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - insert: { depth_mm: 100, speed_mm_s: 0.01, within_s: 2 }
