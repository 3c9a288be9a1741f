name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - repeat:
      times: 2
      steps:
        - clear_fault: { fault: heartbeat_stop }
        - inject: { fault: heartbeat_stop }
