name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  stroke: { enabled: no }
steps:
  - wait: { for_s: 0.1 }
