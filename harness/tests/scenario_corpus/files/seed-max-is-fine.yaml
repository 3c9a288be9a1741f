name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
seed: 18446744073709551615
steps:
  - wait: { for_s: 1 }
