name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - wait: { for_s: ÿþ }
