name: corpus-case
description: 1.5
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
