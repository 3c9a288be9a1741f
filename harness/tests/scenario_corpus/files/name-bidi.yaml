name: "ab\u202ecd"
description: A name that breaks the pattern.
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
