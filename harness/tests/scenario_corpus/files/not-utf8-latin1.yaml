name: corpus-case
description: Café mistake per file.
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
