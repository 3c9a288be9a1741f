name: bad
description: A deliberately broken scenario for the error tests.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect: { signal: middle.theta1_deg, within_s: 1, value: 0, tolerance: 1 }
