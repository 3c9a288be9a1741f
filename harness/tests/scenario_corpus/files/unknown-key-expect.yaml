name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect: { signal: stroke_mm, within_s: 1, below: 3, for_s: 1 }
