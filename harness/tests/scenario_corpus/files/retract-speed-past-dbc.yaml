name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - retract: { speed_mm_s: 600, within_s: 2 }
