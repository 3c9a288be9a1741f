name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - wait:
      for_s: 1
      checks: { joint_limits: { tolerance_deg: 90 } }
