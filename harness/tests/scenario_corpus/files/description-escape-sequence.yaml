name: corpus-case
description: "colour \e[31mred"
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
