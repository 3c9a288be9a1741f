name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  faults:
    allowed:
      - { board: gear, code: Stall }
      - { code: None }
steps:
  - wait: { for_s: 0.1 }
