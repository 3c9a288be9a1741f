name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - wiat: { for_s: 1 }
