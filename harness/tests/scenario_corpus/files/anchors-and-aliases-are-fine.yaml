name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - wait: &w { for_s: 0.1 }
  - wait: *w
