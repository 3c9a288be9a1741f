name: bad
description: A deliberately broken scenario for the error tests.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect_fault: { board: servo, code: TendonSnap, within_s: 0.5 }
