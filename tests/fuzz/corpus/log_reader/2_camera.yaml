image_width: 32
image_height: 24
camera_name: onboard
camera_matrix:
  rows: 3
  cols: 3
  data: [21.965852660549423, 0, 15.5, 0, 21.965852660549423, 11.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0, 0, 0, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [21.965852660549423, 0, 15.5, 0, 0, 21.965852660549423, 11.5, 0, 0, 0, 1, 0]
