name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - insert: { depth_mm: 0, within_s: 2 }
