#!/usr/bin/env python3
"""Draws the example maps in maps/ (map_server format: YAML + P5 PGM), deterministically.

Run from the repository root: python3 tools/make_maps.py
The PGMs use map_saver's values: 254 free, 0 occupied, 205 unknown.
"""
import random

FREE, OCC, UNKNOWN = 254, 0, 205


class Canvas:
    def __init__(self, w_m, h_m, res):
        self.res = res
        self.w = int(round(w_m / res))
        self.h = int(round(h_m / res))
        self.px = [[UNKNOWN] * self.w for _ in range(self.h)]  # px[row from bottom][col]

    def rect(self, x0, y0, x1, y1, v):
        """Fills the rectangle [x0, x1] x [y0, y1] given in metres."""
        c0, c1 = int(x0 / self.res), int(x1 / self.res)
        r0, r1 = int(y0 / self.res), int(y1 / self.res)
        for r in range(max(0, r0), min(self.h, r1 + 1)):
            row = self.px[r]
            for c in range(max(0, c0), min(self.w, c1 + 1)):
                row[c] = v

    def room(self, x0, y0, x1, y1, wall=0.1):
        self.rect(x0, y0, x1, y1, OCC)
        self.rect(x0 + wall, y0 + wall, x1 - wall, y1 - wall, FREE)

    def door(self, x0, y0, x1, y1):
        self.rect(x0, y0, x1, y1, FREE)

    def save(self, name, origin):
        with open(f"maps/{name}.pgm", "wb") as f:
            f.write(b"P5\n# CREATOR: ferrobase tools/make_maps.py %.3f m/pix\n%d %d\n255\n" % (self.res, self.w, self.h))
            for r in reversed(range(self.h)):
                f.write(bytes(self.px[r]))
        with open(f"maps/{name}.yaml", "w") as f:
            f.write(
                f"image: {name}.pgm\nresolution: {self.res:.6f}\norigin: [{origin[0]:.6f}, {origin[1]:.6f}, 0.000000]\n"
                "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n\n"
            )


def scan_noise(c, rng, n):
    """Speckles on walls and a little free-space noise, as a real laser-built map has."""
    for _ in range(n):
        r, col = rng.randrange(1, c.h - 1), rng.randrange(1, c.w - 1)
        if c.px[r][col] == OCC and rng.random() < 0.5:
            c.px[r + rng.choice((-1, 1))][col] = OCC
        elif c.px[r][col] == FREE and rng.random() < 0.02:
            c.px[r][col] = UNKNOWN


def office():
    rng = random.Random(11)
    c = Canvas(40.0, 25.0, 0.05)
    # Outer shell, then a corridor along y = 11..14 and rooms on both sides.
    c.room(1.0, 1.0, 39.0, 24.0, wall=0.15)
    c.rect(1.0, 10.9, 39.0, 11.05, OCC)
    c.rect(1.0, 13.95, 39.0, 14.1, OCC)
    # Rooms south of the corridor (y 1..11): walls at x = 9, 17, 27.
    for x in (9.0, 17.0, 27.0):
        c.rect(x, 1.0, x + 0.12, 11.0, OCC)
    # Rooms north (y 14..24): walls at x = 8, 20, 30.
    for x in (8.0, 20.0, 30.0):
        c.rect(x, 14.0, x + 0.12, 24.0, OCC)
    # Doors (0.9 m) from each room onto the corridor.
    for x in (4.0, 12.5, 21.5, 32.0):
        c.door(x, 10.85, x + 0.9, 11.1)
    for x in (3.5, 13.5, 24.5, 34.0):
        c.door(x, 13.9, x + 0.9, 14.15)
    # Corridor ends open into a lobby on the east side.
    c.door(27.0, 11.1, 27.2, 13.9)
    # Conference room (north, 20..30): a long table and chairs.
    c.rect(22.5, 17.5, 27.5, 19.0, OCC)
    for x in range(23, 28):
        c.rect(x, 16.8, x + 0.4, 17.2, OCC)
        c.rect(x, 19.3, x + 0.4, 19.7, OCC)
    # Desks in the open office (north, 8..20) and the south rooms.
    for x in (9.5, 12.5, 15.5):
        for y in (16.0, 19.5, 22.0):
            c.rect(x, y, x + 1.6, y + 0.8, OCC)
    for (x0, x1) in ((1.2, 9.0), (9.1, 17.0), (17.1, 27.0), (27.1, 38.8)):
        c.rect(x0 + 0.3, 2.0, x0 + 2.0, 2.8, OCC)
        c.rect(x1 - 2.0, 7.5, x1 - 0.4, 8.3, OCC)
    # Kitchen counter and pillars.
    c.rect(31.0, 22.8, 38.5, 23.6, OCC)
    for x in (10.0, 20.0, 30.0):
        c.rect(x, 12.4, x + 0.3, 12.7, OCC)
    scan_noise(c, rng, 4000)
    c.save("office", (-1.0, -1.0))


def lab():
    rng = random.Random(5)
    c = Canvas(12.0, 10.0, 0.05)
    c.room(0.5, 0.5, 11.5, 9.5, wall=0.12)
    # Benches along the walls and an island.
    c.rect(0.6, 8.6, 6.0, 9.4, OCC)
    c.rect(10.6, 1.0, 11.4, 6.0, OCC)
    c.rect(4.0, 3.5, 7.5, 5.0, OCC)
    # A storage alcove behind a partition with a 1 m gap.
    c.rect(8.0, 0.5, 8.1, 4.0, OCC)
    c.door(8.0, 2.0, 8.1, 3.0)
    # Chairs and a robot charging dock.
    for x, y in ((3.2, 4.0), (8.2, 4.2), (5.0, 2.6), (6.5, 5.8)):
        c.rect(x, y, x + 0.45, y + 0.45, OCC)
    c.rect(0.6, 4.5, 0.9, 5.2, OCC)
    scan_noise(c, rng, 800)
    c.save("lab", (-0.5, -0.5))


if __name__ == "__main__":
    office()
    lab()
