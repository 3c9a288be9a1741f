name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - inject: { fault: board_silent, board: gear }
  - clear_fault: { fault: board_silent }
