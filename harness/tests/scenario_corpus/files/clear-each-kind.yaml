name: corpus-case
description: One mistake per file.
carcass: cherry-valley-duck
steps:
  - inject: { fault: servo_stall }
  - clear_fault: { fault: servo_stall }
  - inject: { fault: gear_stall }
  - clear_fault: { fault: gear_stall }
  - inject: { fault: stage_stall }
  - clear_fault: { fault: stage_stall }
  - inject: { fault: tendon_slack, extra_mm: 1 }
  - clear_fault: { fault: tendon_slack }
  - inject: { fault: sensor_noise, std_deg: 0.5 }
  - clear_fault: { fault: sensor_noise }
  - inject: { fault: sensor_offset, joint: left.theta2_deg, offset_deg: 3 }
  - clear_fault: { fault: sensor_offset, joint: left.theta2_deg }
  - inject: { fault: sensor_offset, joint: right.theta1_deg, offset_deg: 3 }
  - clear_fault: { fault: sensor_offset }
  - inject: { fault: board_silent, board: gear }
  - clear_fault: { fault: board_silent, board: gear }
  - inject: { fault: heartbeat_stop }
  - clear_fault: { fault: heartbeat_stop }
