name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
seed: .nan
steps:
  - wait: { for_s: 1 }
