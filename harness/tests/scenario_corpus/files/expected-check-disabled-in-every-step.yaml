name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  faults: { enabled: false }
steps:
  - wait:
      for_s: 1
      checks: { faults: { enabled: false } }
expected_failure: { check: faults }
