name: corpus-case
description: No steps.
carcass: cherry-valley-duck
