name: corpus-case
description: >
  A folded block
  on two lines.
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
