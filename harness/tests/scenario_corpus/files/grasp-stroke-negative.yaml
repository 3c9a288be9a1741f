name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - grasp: { stroke_mm: -0.1, within_s: 2 }
