name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - inject: { fault: sensor_offset, joint: left.theta2_deg, offset_deg: 3 }
  - clear_fault: { fault: sensor_offset, joint: stroke_mm }
