name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - grasp: { until: { signal: stroke_mm, above: 5 }, no_wait: true }
