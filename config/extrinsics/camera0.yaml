%YAML:1.0
---
# Camera 0 as the world frame itself (the demo's single synthetic camera): world = camera frame.
camera_id: 0
date: "2026-01-01"
method: "identity: camera 0 defines the world frame"
position_m: [ 0., 0., 0. ]
orientation_wxyz: [ 1., 0., 0., 0. ]
