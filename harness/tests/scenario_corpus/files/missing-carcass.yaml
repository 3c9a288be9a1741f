name: corpus-case
description: No carcass.
steps:
  - wait: { for_s: 1 }
