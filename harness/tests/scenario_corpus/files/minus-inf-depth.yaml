name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - retract: { depth_mm: -.inf, within_s: 2 }
