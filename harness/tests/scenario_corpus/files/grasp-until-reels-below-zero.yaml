name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - grasp:
      until: { signal: middle.theta3_deg, below: -30 }
      within_s: 2
      checks: { stroke: { min_mm: -5, max_mm: -1 } }
