name: corpus-case
description: |
  line one
  line two
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
