name: bad
description: A deliberately broken scenario for the error tests.
carcass: cherry-valley-duck
checks:
  joint_limits:
    left: { theta1_deg: [90, -90] }
steps:
  - enable: {}
