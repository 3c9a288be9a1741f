description: No name.
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
