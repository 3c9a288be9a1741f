name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - grasp: { until: { signal: stroke_mm, below: 9, above: 1 }, within_s: 2 }
