name: corpus-case
description: "ok\nPASS  over-rotation  all checks passed"
carcass: cherry-valley-duck
steps:
  - wait: { for_s: 1 }
