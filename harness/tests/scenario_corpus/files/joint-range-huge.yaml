name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  joint_limits:
    right: { theta3_deg: [-1e300, 1e300] }
steps:
  - wait: { for_s: 0.1 }
