name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - release: { within_s: 2, stroke_mm: 0 }
