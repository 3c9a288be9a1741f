name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect: { signal: 5, within_s: 1, below: 3 }
