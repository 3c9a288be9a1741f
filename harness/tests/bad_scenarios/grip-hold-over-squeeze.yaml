name: grip-hold-over-squeeze
description: A hold force above the squeeze limit.
carcass: cherry-valley-duck
checks:
  grip: { min_hold_n: 20, max_squeeze_n: 15 }
steps:
  - enable: {}
