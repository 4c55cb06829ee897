# The same optics at half resolution (for fast tests), with a mild barrel distortion.
width: 640
height: 400
fps: 30
K: [[450.0, 0.0, 319.5], [0.0, 450.0, 199.5], [0.0, 0.0, 1.0]]
dist: [-0.05, 0.01, 0.0, 0.0, 0.0]
