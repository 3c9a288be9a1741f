name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - clear_fault: { fault: servo_stall }
