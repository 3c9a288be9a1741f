name: "123"
description: A quoted name.
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
