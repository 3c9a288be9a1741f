name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  interference: { min_clearance_mm: 1 }
steps:
  - wait: { for_s: 0.1 }
