# A small flat drawn for househelper (examples/maps/draw_flat.py), in the format
# ROS map_server reads and map_saver writes: 5 cm a pixel, its lower-left corner at
# (-1.2, -0.8) m in the map frame.
image: flat.pgm
mode: trinary
resolution: 0.05
origin: [-1.2, -0.8, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
