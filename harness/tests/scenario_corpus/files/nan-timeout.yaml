name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
timeout_s: .nan
steps:
  - wait: { for_s: 1 }
