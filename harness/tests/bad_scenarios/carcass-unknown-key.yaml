name: carcass-unknown-key
description: A carcass mapping with a key it does not have.
carcass: { preset: broiler, viscera: 1.0 }
steps:
  - enable: {}
