name: corpus-case
description: true
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
