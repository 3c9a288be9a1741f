name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
timeout_s: 1
steps:
  - wait: { for_s: 0.8 }
  - wait: { for_s: 0.8 }
