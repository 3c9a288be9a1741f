name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - rotate: { theta1_deg: -1e400, within_s: 2 }
