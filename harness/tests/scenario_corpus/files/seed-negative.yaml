name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
seed: -1
steps:
  - wait: { for_s: 1 }
