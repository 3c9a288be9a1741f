name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
checks:
  stroke:
	max_mm: 8
steps:
  - wait: { for_s: 1 }
