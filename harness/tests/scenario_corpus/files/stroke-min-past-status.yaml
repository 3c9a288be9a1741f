name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  stroke: { min_mm: -11 }
steps:
  - wait: { for_s: 0.1 }
