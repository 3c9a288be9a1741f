name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - release: { speed_mm_s: 101, within_s: 2 }
