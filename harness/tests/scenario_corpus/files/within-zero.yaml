name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect: { signal: stroke_mm, within_s: 0, below: 1 }
