name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  joint_limits:
    middle: { theta1_deg: [-10, 10] }
steps:
  - wait: { for_s: 0.1 }
