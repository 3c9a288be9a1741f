name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - grasp: { stroke_mm: 5, within_s: 2, stroke_mm: 6 }
