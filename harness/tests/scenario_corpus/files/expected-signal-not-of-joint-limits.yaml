name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
expected_failure: { check: joint_limits, signal: stroke_mm }
