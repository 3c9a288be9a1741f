name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - clear_fault: { fault: sensor_noise, std_deg: 0 }
