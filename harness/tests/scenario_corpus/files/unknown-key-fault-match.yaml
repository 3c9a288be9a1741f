name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  faults:
    allowed:
      - { code: Stall, boards: servo }
steps:
  - wait: { for_s: 0.1 }
