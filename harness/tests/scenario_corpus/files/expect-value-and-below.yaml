name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect: { signal: stroke_mm, within_s: 1, value: 3, tolerance: 1, below: 4 }
