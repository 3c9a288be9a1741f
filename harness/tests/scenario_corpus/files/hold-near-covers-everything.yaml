name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - hold: { for_s: 1, signal: left.theta1_deg, value: 0, tolerance: 180 }
