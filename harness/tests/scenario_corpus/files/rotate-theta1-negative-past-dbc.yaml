name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - rotate: { theta1_deg: -90.5, within_s: 2 }
