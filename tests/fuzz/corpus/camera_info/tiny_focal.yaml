image_width: 640
image_height: 480
camera_matrix: {rows: 3, cols: 3, data: [1e-20, 0, 1e30, 0, 1e-20, 240, 0, 0, 1]}
