name: 123
description: A name YAML reads as a number.
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
