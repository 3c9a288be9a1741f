name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - rotate: { theta1_deg: .nan, within_s: 2 }
