name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - inject: { fault: sensor_offset, joint: left.theta2_deg, offset_deg: 181 }
