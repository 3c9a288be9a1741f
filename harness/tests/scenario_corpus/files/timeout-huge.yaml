name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
timeout_s: 1e9
steps:
  - wait: { for_s: 1 }
