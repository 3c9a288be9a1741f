name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - enable: {}
  - expect: { signal: servo.current_a, within_s: 1, above: -1 }
