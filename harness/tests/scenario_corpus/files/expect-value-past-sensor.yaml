name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect: { signal: left.theta2_deg, within_s: 1, value: 181, tolerance: 1 }
