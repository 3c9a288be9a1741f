name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - retract:
      within_s: 3
      checks:
        joint_limits:
          left: { theta1_deg: [-80, 80] }
