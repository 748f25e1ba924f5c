%YAML:1.0
---
# Camera 2 of the synthetic 3-camera cell: 0.781 m from the volume centre (the world origin),
# looking at it, image rows along the world's +y (down). Exact: the synthetic camera is rendered at
# this pose ([source.sim] extrinsics) and the fuser maps its poses with it.
camera_id: 2
date: "2026-01-01"
method: "simulated: the synthetic camera's own pose"
position_m: [ -0.43, -0.2, -0.62 ]
orientation_wxyz: [ 0.9463901916034413, -0.12330042287896754, 0.29606543872161506, 0.03857287841537416 ]
