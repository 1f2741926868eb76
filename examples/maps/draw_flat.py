"""Draws examples/maps/flat.pgm, a small occupancy map of a flat in ROS map_server's
format (as map_saver writes it: 254 free, 0 occupied, 205 unknown), at 5 cm a pixel.

A 6 x 4 m flat of four rooms (living room, bedroom, kitchen, hall with a bathroom
corner) with 10 cm walls and 80-90 cm doorways, its furniture, four chair legs, one
speck of laser noise and a mirror the laser did not see past, inside unknown space. Run from anywhere: it writes beside itself.
"""

from pathlib import Path

WIDTH, HEIGHT = 140, 100  # pixels: 7 x 5 m
FREE, OCCUPIED, UNKNOWN = 254, 0, 205

image = [[UNKNOWN] * WIDTH for _ in range(HEIGHT)]


def fill(x0: int, y0: int, x1: int, y1: int, value: int) -> None:
    """Pixels x0..x1, y0..y1 (inclusive; row 0 at the top) set to value."""
    for y in range(y0, y1 + 1):
        for x in range(x0, x1 + 1):
            image[y][x] = value


# The flat: outer walls 2 px thick around 6 x 4 m of floor.
fill(10, 10, 129, 89, OCCUPIED)
fill(12, 12, 127, 87, FREE)
# Interior walls, each with its doorway cut free.
fill(70, 12, 71, 57, OCCUPIED)  # living room | bedroom
fill(70, 32, 71, 49, FREE)  # door, 90 cm
fill(12, 58, 127, 59, OCCUPIED)  # the rooms above | kitchen and hall below
fill(30, 58, 47, 59, FREE)  # living room to kitchen, 90 cm
fill(90, 58, 105, 59, FREE)  # bedroom to hall, 80 cm
fill(62, 60, 63, 87, OCCUPIED)  # kitchen | hall
fill(62, 66, 63, 81, FREE)  # door, 80 cm
fill(108, 60, 109, 87, OCCUPIED)  # hall | bathroom
fill(108, 64, 109, 79, FREE)  # door, 80 cm
# Furniture, 10 cm or more from the walls, passages of 60 cm or more beside it.
fill(14, 14, 49, 27, OCCUPIED)  # sofa, 1.8 x 0.7 m
fill(24, 36, 39, 43, OCCUPIED)  # coffee table
fill(94, 14, 125, 45, OCCUPIED)  # bed, 1.6 x 1.6 m
fill(74, 14, 85, 29, OCCUPIED)  # wardrobe
fill(14, 62, 27, 85, OCCUPIED)  # kitchen counter along the left wall
fill(36, 68, 51, 75, OCCUPIED)  # dining table
for x, y in ((33, 68), (53, 68), (33, 74), (53, 74)):
    fill(x, y, x + 1, y + 1, OCCUPIED)  # chair legs, 10 cm
fill(114, 78, 125, 85, OCCUPIED)  # bath tub end
fill(84, 82, 87, 85, UNKNOWN)  # a mirror the laser did not see past
image[46][60] = OCCUPIED  # one speck of laser noise

out = Path(__file__).with_name("flat.pgm")
out.write_bytes(b"P5\n%d %d\n255\n" % (WIDTH, HEIGHT) + bytes(v for row in image for v in row))
print(f"wrote {out}: {WIDTH} x {HEIGHT} pixels")
