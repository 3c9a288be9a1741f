name: corpus-case
description: yes
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
