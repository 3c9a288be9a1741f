name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  bus_health: { max_error_frames: 4294967296 }
steps:
  - wait: { for_s: 0.1 }
