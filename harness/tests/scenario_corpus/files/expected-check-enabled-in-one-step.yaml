name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  stroke: { enabled: false }
steps:
  - grasp:
      stroke_mm: 9
      within_s: 2
      checks: { stroke: { enabled: true, max_mm: 8 } }
expected_failure: { check: stroke, signal: stroke_mm }
