name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
<<: { seed: 3 }
steps:
  - wait: { for_s: 1 }
