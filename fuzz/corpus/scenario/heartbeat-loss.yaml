# yaml-language-server: $schema=../scenario.schema.json
name: heartbeat-loss
description: >
  When the harness stops its heartbeat, every drive board must notice and report Watchdog within
  half a second. Passes through expect_fault.
carcass: cherry-valley-duck
timeout_s: 10
checks:
  # The harness's own heartbeat is not a received message: cycle times stay checked.
  cycle_time: { enabled: true }
steps:
  - enable: {}
  - wait: { for_s: 0.5 }
  - inject: { fault: heartbeat_stop }
  - expect_fault: { board: servo, code: Watchdog, within_s: 0.5 }
  - expect_fault: { board: gear, code: Watchdog, within_s: 0.5 }
  - expect_fault: { board: stage, code: Watchdog, within_s: 0.5 }
