name: corpus-case
description: ~
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
