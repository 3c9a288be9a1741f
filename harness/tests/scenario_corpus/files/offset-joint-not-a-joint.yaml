name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - inject: { fault: sensor_offset, joint: stroke_mm, offset_deg: 3 }
