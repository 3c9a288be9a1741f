name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  cycle_time: { tolerance_pct: 1000 }
steps:
  - wait: { for_s: 0.1 }
