name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - hold: { for_s: 1, signal: stroke_mm, between: 5 }
