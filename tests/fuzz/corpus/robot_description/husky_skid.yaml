name: husky
body: {min: [-0.5, -0.34, 0], max: [0.5, 0.34, 0.4]}
kinematics: {type: skid_steer, track: 0.5708, wheelbase: 0.512}
wheel_radius: 0.1651
camera_mount: {xyz: [0.4, 0, 0.5], rpy: [0, 0, 0]}
mesh: husky.stl
