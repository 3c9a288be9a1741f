name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - inject: { fault: tendon_break, extra_mm: 2 }
