name: corpus-case
description: An unknown carcass.
carcass: chicken
steps:
  - wait: { for_s: 1 }
