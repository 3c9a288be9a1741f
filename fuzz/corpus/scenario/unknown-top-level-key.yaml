name: bad
description: A deliberately broken scenario for the error tests.
carcass: cherry-valley-duck
repeat: 3
steps:
  - enable: {}
