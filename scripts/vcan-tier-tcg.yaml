# The twin's configuration for the vcan tier under software emulation (TCG) only.
# An emulated VM stalls a 1 kHz loop for up to ~60 ms at a time (measured: the twin's and the
# harness's late ticks). The firmware's command watchdog (50 ms) and heartbeat watchdog
# (100 ms) would then trip on a stalled emulator, not on a silent master; here they are
# widened so the tier judges the boards. With KVM or a host with vcan the defaults apply.
boards:
  command_timeout_ms: 150
  heartbeat_timeout_ms: 250
