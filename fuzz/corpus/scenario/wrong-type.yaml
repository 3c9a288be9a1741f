name: bad
description: A deliberately broken scenario for the error tests.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - rotate: { theta1_deg: sixty, within_s: 2 }
