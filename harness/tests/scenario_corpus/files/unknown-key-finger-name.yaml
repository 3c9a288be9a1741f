name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  joint_limits:
    thumb: {}
steps:
  - wait: { for_s: 0.1 }
