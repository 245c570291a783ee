name: spir-ugv
body: {min: [-0.3, -0.35, 0], max: [1.3, 0.35, 0.7]}
kinematics: {type: ackermann, wheelbase: 1, track: 0.6, max_steering: 0.6}
wheel_radius: 0.2
dynamics: {speed_time_constant: 0.3, max_acceleration: 1, max_steering_rate: 1, control_period: 0.02}
camera_mount: {xyz: [1, 0, 1.1], rpy: [-0, 0.2, 0]}
camera_info: camera.yaml
