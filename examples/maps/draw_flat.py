"""Draws examples/maps/flat.pgm, a small occupancy map of a flat in ROS map_server's
format (as map_saver writes it: 254 free, 0 occupied, 205 unknown), at 5 cm a pixel.

A 6 x 4 m flat of four rooms (living room, bedroom, kitchen, hall with a bathroom
corner) with 10 cm walls and 80-90 cm doorways, its furniture, four chair legs and one
speck of laser noise, inside unknown space. Run from anywhere: it writes beside itself.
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
fill(70, 24, 71, 41, FREE)  # door, 90 cm
fill(12, 58, 127, 59, OCCUPIED)  # the rooms above | kitchen and hall below
fill(30, 58, 47, 59, FREE)  # living room to kitchen, 90 cm
fill(96, 58, 111, 59, FREE)  # bedroom to hall, 80 cm
fill(62, 60, 63, 87, OCCUPIED)  # kitchen | hall
fill(62, 66, 63, 81, FREE)  # door, 80 cm
fill(108, 60, 109, 87, OCCUPIED)  # hall | bathroom
fill(108, 64, 109, 79, FREE)  # door, 80 cm
# Furniture.
fill(14, 14, 53, 29, OCCUPIED)  # sofa against the top wall, 2 x 0.8 m
fill(26, 36, 45, 47, OCCUPIED)  # coffee table
fill(90, 14, 121, 53, OCCUPIED)  # bed, 1.6 x 2 m
fill(74, 14, 85, 33, OCCUPIED)  # wardrobe
fill(14, 78, 59, 85, OCCUPIED)  # kitchen counter along the bottom wall
fill(26, 64, 45, 73, OCCUPIED)  # dining table
for x, y in ((22, 62), (48, 62), (22, 74), (48, 74)):
    fill(x, y, x + 1, y + 1, OCCUPIED)  # chair legs, 10 cm
fill(114, 80, 125, 85, OCCUPIED)  # bath tub end
fill(84, 80, 87, 83, UNKNOWN)  # a mirror the laser did not see past
image[46][60] = OCCUPIED  # one speck of laser noise

out = Path(__file__).with_name("flat.pgm")
out.write_bytes(b"P5\n%d %d\n255\n" % (WIDTH, HEIGHT) + bytes(v for row in image for v in row))
print(f"wrote {out}: {WIDTH} x {HEIGHT} pixels")
