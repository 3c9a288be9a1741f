name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - inject: { fault: gear_stall }
  - clear_fault: { fault: servo_stall }
