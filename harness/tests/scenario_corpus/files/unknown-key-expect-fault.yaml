name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect_fault: { board: servo, code: Stall, within_s: 1, active: true }
