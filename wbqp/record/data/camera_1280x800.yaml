# A 1280 x 800 global-shutter camera, about 70 degrees horizontal field of view, no distortion.
width: 1280
height: 800
fps: 30
K: [[900.0, 0.0, 639.5], [0.0, 900.0, 399.5], [0.0, 0.0, 1.0]]
dist: [0.0, 0.0, 0.0, 0.0, 0.0]
