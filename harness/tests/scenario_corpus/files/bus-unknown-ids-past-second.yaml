name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  bus_health: { max_unknown_ids: 1091 }
steps:
  - wait: { for_s: 0.1 }
