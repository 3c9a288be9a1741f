name: bad
description: A deliberately broken scenario for the error tests.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - squeeze: { stroke_mm: 7.5, within_s: 2 }
