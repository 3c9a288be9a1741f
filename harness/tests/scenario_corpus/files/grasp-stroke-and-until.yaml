name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - grasp: { stroke_mm: 5, until: { signal: stroke_mm, above: 5 }, within_s: 2 }
