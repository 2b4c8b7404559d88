#!/usr/bin/env python3
"""A height map the repository does not ship, for acceptance runs on unseen input, tileable and
deterministic: `walls` (the default), Worley ridges (thin walls between cells) over a few octaves
of value noise; `spikes`, narrow cones a few texels wide scattered over gentle value noise.

    python3 scripts/gen_heightmap.py OUT.png [SIDE] [SEED] [walls|spikes]

Writes an 8-bit grey PNG in the height convention (white = high), SIDE x SIDE (default 512),
with no dependency beyond the standard library.
"""
import math
import random
import struct
import sys
import zlib


def png_grey8(path, side, rows):
    raw = b"".join(b"\x00" + bytes(r) for r in rows)
    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", side, side, 8, 0, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


def main():
    out = sys.argv[1]
    side = int(sys.argv[2]) if len(sys.argv) > 2 else 512
    rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else 7)
    kind = sys.argv[4] if len(sys.argv) > 4 else "walls"
    if kind not in ("walls", "spikes"):
        sys.exit(f"gen_heightmap: kind {kind!r}: expected walls or spikes")
    spikes = [(rng.random(), rng.random(), 0.5 + 0.5 * rng.random()) for _ in range(90)]
    radius = 5.0 / side  # a spike's base radius: 5 texels
    cells = 6
    points = [[(rng.random(), rng.random()) for _ in range(cells)] for _ in range(cells)]
    lattice = [[rng.random() for _ in range(16)] for _ in range(16)]

    def value_noise(u, v, freq):
        x, y = u * freq, v * freq
        i, j = int(math.floor(x)), int(math.floor(y))
        fx, fy = x - i, y - j
        sx, sy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
        g = lambda a, b: lattice[a % freq % 16][b % freq % 16]
        top = g(i, j) + (g(i + 1, j) - g(i, j)) * sx
        bottom = g(i, j + 1) + (g(i + 1, j + 1) - g(i, j + 1)) * sx
        return top + (bottom - top) * sy

    rows = []
    for py in range(side):
        v = (py + 0.5) / side
        row = []
        for px in range(side):
            u = (px + 0.5) / side
            cu, cv = u * cells, v * cells
            ci, cj = int(cu), int(cv)
            d = []
            for dj in (-1, 0, 1):
                for di in (-1, 0, 1):
                    i, j = ci + di, cj + dj
                    ox, oy = points[j % cells][i % cells]
                    dx, dy = i + ox - cu, j + oy - cv
                    d.append(math.hypot(dx, dy))
            d.sort()
            base = sum(value_noise(u, v, f) / f for f in (2, 4, 8)) / 1.75
            if kind == "walls":
                wall = max(0.0, 1.0 - (d[1] - d[0]) * 12.0)  # thin walls at the cell borders
                h = 0.55 * base + 0.45 * wall
            else:
                peak = 0.0
                for sx, sy, tall in spikes:
                    dx = (u - sx + 0.5) % 1.0 - 0.5  # tileable distance
                    dy = (v - sy + 0.5) % 1.0 - 0.5
                    r = math.hypot(dx, dy) / radius
                    if r < 1.0:
                        peak = max(peak, tall * (1.0 - r))
                h = 0.35 * base + 0.65 * peak
            row.append(max(0, min(255, int(round(h * 255)))))
        rows.append(row)
    png_grey8(out, side, rows)


if __name__ == "__main__":
    main()
