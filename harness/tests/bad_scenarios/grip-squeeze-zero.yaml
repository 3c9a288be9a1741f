name: grip-squeeze-zero
description: A squeeze limit of 0 N, which no grip could pass.
carcass: cherry-valley-duck
checks:
  grip: { max_squeeze_n: 0 }
steps:
  - enable: {}
