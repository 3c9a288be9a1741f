name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - insert: { depth_mm: 100, within_s: 2, depth: 1 }
