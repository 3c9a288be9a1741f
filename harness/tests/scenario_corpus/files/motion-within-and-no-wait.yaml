name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - rotate: { theta1_deg: 30, within_s: 2, no_wait: true }
