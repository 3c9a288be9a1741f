name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - grasp: { until: { signal: servo.current_a, above: 0 }, within_s: 2 }
