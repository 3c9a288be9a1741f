name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - inject: { fault: tendon_break }
  - clear_fault: { fault: tendon_break }
