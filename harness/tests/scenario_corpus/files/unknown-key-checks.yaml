name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  strokes: {}
steps:
  - wait: { for_s: 0.1 }
