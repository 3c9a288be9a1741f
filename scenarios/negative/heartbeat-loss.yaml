# yaml-language-server: $schema=../scenario.schema.json
name: heartbeat-loss
description: >
  When the harness stops its heartbeat, every drive board must notice and report Watchdog within
  half a second. Passes through expect_fault.
carcass: cherry-valley-duck
timeout_s: 10
checks:
  # The stopped heartbeat is itself a cyclic message going missing.
  cycle_time: { enabled: false }
steps:
  - enable: {}
  - wait: { for_s: 0.5 }
  - inject: { fault: heartbeat_stop }
  - expect_fault: { board: servo, code: Watchdog, within_s: 0.5 }
  - expect_fault: { board: gear, code: Watchdog, within_s: 0.5 }
  - expect_fault: { board: stage, code: Watchdog, within_s: 0.5 }
