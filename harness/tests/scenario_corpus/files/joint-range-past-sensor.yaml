name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  joint_limits:
    left: { theta2_deg: [-181, 100] }
steps:
  - wait: { for_s: 0.1 }
