image_width: 640
image_height: 480
cameraname: narrow_stereo
camera_matrix:
  r&ws:resolution 3
  : narrow_stereo
camera_madata: [500.0,001, 0.0]
re  data: [500.0,001, 0.0]
rectification_matrix:
  rows:‚Ãıﬂﬂúêìs: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_
  data: [500.0, 0.0, 320.0, 0.0, 0., 500.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0]
