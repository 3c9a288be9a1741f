name: corpus-case
description: "nul\0here"
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
