name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - hold: { for_s: 1, signal: stage.depth_mm, between: [0, 655.35] }
