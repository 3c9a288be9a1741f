name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  faults: { allow: [] }
steps:
  - wait: { for_s: 0.1 }
