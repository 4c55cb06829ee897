# 4 x 5 markers of 45 mm with 10 mm gaps: 0.21 x 0.265 m, fits on A4 paper.
type: grid
dictionary: DICT_4X4_50
markers: [4, 5]
marker_length: 0.045
marker_separation: 0.01
first_id: 0
