name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  joint_limits:
    left: { theta4_deg: [0, 1] }
steps:
  - wait: { for_s: 0.1 }
