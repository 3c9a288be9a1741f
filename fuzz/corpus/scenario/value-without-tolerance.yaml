name: bad
description: A deliberately broken scenario for the error tests.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - hold: { for_s: 0.2, signal: stroke_mm, value: 7.5 }
