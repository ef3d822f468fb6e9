#!/usr/bin/python3
"""The worst contour error of a track run near its corners and elsewhere.

usage: /usr/bin/python3 tools/corner_error.py RUN_DIR [RADIUS_M]

Reads RUN_DIR/summary.json and RUN_DIR/log.csv as `urtrace track` writes them. The corners are
the blended corners (summary.json's scenario.contour.blends[].point_m) or, for a sharp polyline,
its inner points (scenario.contour.points_m without the first and last). A row counts as at a
corner when its desired point (xd_m, yd_m, zd_m) lies within RADIUS_M (default 0.01 m) of one;
the script prints the largest ec_m at the corners and elsewhere, in micrometres.
"""
import csv
import json
import math
import sys


def main(argv):
    if len(argv) not in (2, 3):
        sys.exit(__doc__.strip().splitlines()[2])
    run = argv[1]
    radius = float(argv[2]) if len(argv) == 3 else 0.01
    with open(run + "/summary.json") as f:
        contour = json.load(f)["scenario"]["contour"]
    corners = [b["point_m"] for b in contour.get("blends", [])]
    if not corners and contour.get("type") == "polyline":
        corners = contour.get("points_m", [])[1:-1]
    worst = {"corners": 0.0, "elsewhere": 0.0}
    with open(run + "/log.csv") as f:
        for row in csv.DictReader(f):
            x = (float(row["xd_m"]), float(row["yd_m"]), float(row["zd_m"]))
            near = any(math.dist(x, c) < radius for c in corners)
            key = "corners" if near else "elsewhere"
            worst[key] = max(worst[key], float(row["ec_m"]))
    print("%d corners: worst e_c %.1f um within %g m of one, %.1f um elsewhere"
          % (len(corners), worst["corners"] * 1e6, radius, worst["elsewhere"] * 1e6))


if __name__ == "__main__":
    main(sys.argv)
