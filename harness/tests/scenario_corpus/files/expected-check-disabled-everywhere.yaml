name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  stroke: { enabled: false }
steps:
  - wait:
      for_s: 1
expected_failure: { check: stroke }
