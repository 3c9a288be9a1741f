name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - rotate: { theta1_deg: 30, speed_deg_s: 361, within_s: 2 }
