name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect: { signal: "stroke_mm\nPASS", within_s: 1, below: 3 }
