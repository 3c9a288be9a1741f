name: corpus-case
description: "tab\there"
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
