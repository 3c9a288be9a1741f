name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  cycle_time: { tolerance: 10 }
steps:
  - wait: { for_s: 0.1 }
