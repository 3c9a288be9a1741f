name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  interference: { min_finger_clearance_mm: 101 }
steps:
  - wait: { for_s: 0.1 }
