name: ugv
body: {min: [-0.3, -0.35, 0.0], max: [1.3, 0.35, 0.7]}
kinematics: {type: ackermann, wheelbase: 1.0, track: 0.6, max_steering: 0.6}
wheel_radius: 0.2
dynamics: {speed_time_constant: 0.5, control_period: 0.01}
camera_mount: {xyz: [1.0, 0.0, 1.1], rpy: [0.0, 0.2, 0.0]}
urdf: robot.urdf
