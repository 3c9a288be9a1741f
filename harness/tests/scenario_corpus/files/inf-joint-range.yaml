name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  joint_limits:
    left: { theta1_deg: [-.inf, .inf] }
steps:
  - wait: { for_s: 0.1 }
