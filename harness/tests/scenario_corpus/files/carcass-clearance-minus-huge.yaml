name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  interference: { min_carcass_clearance_mm: -1e6 }
steps:
  - wait: { for_s: 0.1 }
