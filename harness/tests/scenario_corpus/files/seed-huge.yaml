name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
seed: 123456789012345678901234567890
steps:
  - wait: { for_s: 1 }
