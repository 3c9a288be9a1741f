name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - retract: { depth_mm: 260, within_s: 2 }
