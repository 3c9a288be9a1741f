name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  bus_health: { max_counter_gaps: 0.5 }
steps:
  - wait: { for_s: 0.1 }
