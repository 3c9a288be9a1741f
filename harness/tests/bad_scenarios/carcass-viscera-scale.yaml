name: bad-viscera-scale
description: A viscera_scale of 2, outside [0.5, 1].
carcass: { preset: cherry-valley-duck, viscera_scale: 2 }
steps:
  - enable: {}
