name: bad
description: A deliberately broken scenario for the error tests.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect: { signal: left.theta_1_deg, within_s: 1, value: 60, tolerance: 1 }
