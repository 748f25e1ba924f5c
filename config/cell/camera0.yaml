%YAML:1.0
---
# Camera 0 of the synthetic 3-camera cell: 0.743 m from the volume centre (the world origin),
# looking at it, image rows along the world's +y (down). Exact: the synthetic camera is rendered at
# this pose ([source.sim] extrinsics) and the fuser maps its poses with it.
camera_id: 0
date: "2026-01-01"
method: "simulated: the synthetic camera's own pose"
position_m: [ 0.0, -0.25, -0.7 ]
orientation_wxyz: [ 0.9853278417853719, -0.17067232992662074, -0.0, -0.0 ]
