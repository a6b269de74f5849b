#!/usr/bin/python3
"""Ray-traces chessboard calibration pairs of the POV-Ray rig (tests/data/povray/boards/).

The same two cameras as scripts/povray_stereo.py (its camera model, its glowing-sphere
self-check, its render settings and lights: the area light, adaptive antialiasing; only the
fill light at the cameras is brighter, 0.5 against 0.35, as a room lit for calibrating) see the board
`bh4-teleop calibrate` expects by default: 9x6 inner corners, 25 mm squares (10 x 7 squares
on a white card with a 15 mm margin), matte, in front of the same grey wall. The board is
posed as a user would hold it: every fourth view nearly facing the cameras (under 6 deg),
the others turned left/right, up/down or both by 15-40 deg, rolled up to 20 deg, 0.40-0.62 m
away, pushed toward one of nine places of the left image (its corners, edge middles, centre)
as far as it stays whole in both images (5 px margin).

Writes, in the layout `calibrate --left 'DIR/left/*.png' --right 'DIR/right/*.png'` reads:
  OUT/left/NNNNNN.png, OUT/right/NNNNNN.png  8-bit grey, 640x480
  OUT/poses.jsonl  per view: camera_from_board (R row-major, t in m; the board frame of
                   vision/calibration BoardPoints: origin at the first inner corner, x along a
                   row, y down the columns) in the left camera's frame, the tilt and kind

Self-check: each view is found by OpenCV (findChessboardCorners, then cornerSubPix with the
project's window, a third of the corner spacing) in both images, or drawn again (as a user
retakes a view the calibration did not find); the corners must lie within 0.3 px of the
pinhole projection of the true corners (prints the mean and max).

Usage: scripts/povray_boards.py [OUT] [COUNT] (default tests/data/povray/boards, 40 pairs).
"""

import json
import math
import os
import sys
import tempfile

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import povray_stereo as ps  # noqa: E402  the rig, its camera model and its renderer

COLS, ROWS, SQUARE = 9, 6, 0.025  # inner corners, m
MARGIN = 0.015  # m, white card around the outer squares
EDGE_PX = 5.0  # the whole card this far inside both images


def board_points():
    """Inner corners in the board frame, row by row (as BoardPoints)."""
    return np.array([[c * SQUARE, r * SQUARE, 0.0] for r in range(ROWS) for c in range(COLS)])


def card_outline():
    lo = np.array([-SQUARE - MARGIN, -SQUARE - MARGIN])
    hi = np.array([COLS * SQUARE + MARGIN, ROWS * SQUARE + MARGIN])
    return np.array([[lo[0], lo[1], 0], [hi[0], lo[1], 0], [hi[0], hi[1], 0], [lo[0], hi[1], 0]])


def project(cam_index, points_left):
    """Pixels of left-frame points in camera 0 or 1 (nan behind the camera)."""
    cam = ps.CAMERAS[cam_index]
    if cam_index == 1:
        r, t = ps.right_from_left()
        points_left = points_left @ r.T + t.ravel()
    z = points_left[:, 2]
    u = cam["f"] * points_left[:, 0] / z + cam["cx"]
    v = cam["f"] * points_left[:, 1] / z + cam["cy"]
    return np.where(z[:, None] > 0, np.column_stack([u, v]), np.nan)


def inside_both(rotation, origin):
    corners = card_outline() @ rotation.T + origin
    for cam in (0, 1):
        uv = project(cam, corners)
        if not np.all(np.isfinite(uv)):
            return False
        if uv[:, 0].min() < EDGE_PX or uv[:, 0].max() > ps.W - 1 - EDGE_PX:
            return False
        if uv[:, 1].min() < EDGE_PX or uv[:, 1].max() > ps.H - 1 - EDGE_PX:
            return False
    return True


def view_rotation(kind, rng):
    """camera_from_board rotation of one view (the board's z away from the cameras)."""
    def turn():
        return rng.choice([-1, 1]) * rng.uniform(15, 40)

    if kind == "frontal":
        pitch, yaw = rng.uniform(-6, 6), rng.uniform(-6, 6)
    elif kind == "left/right":
        pitch, yaw = rng.uniform(-6, 6), turn()
    elif kind == "up/down":
        pitch, yaw = turn(), rng.uniform(-6, 6)
    else:
        pitch, yaw = turn() * 0.8, turn() * 0.8
    roll = rng.uniform(-20, 20)
    return ps.rot_z(roll) @ ps.rot_y(yaw) @ ps.rot_x(pitch)


def draw_pose(index, rng):
    """One view (rotation, origin, kind, tilt deg): the board pushed toward one of nine
    places of the left image, as far as the card stays whole in both images."""
    kinds = ["frontal", "left/right", "up/down", "both"]
    places = [(-1, -1), (1, 1), (1, -1), (-1, 1), (0, 0), (-1, 0), (1, 0), (0, -1), (0, 1)]
    centre_b = np.array([(COLS - 1) * SQUARE / 2, (ROWS - 1) * SQUARE / 2, 0.0])
    cam = ps.CAMERAS[0]
    kind, place = kinds[index % 4], places[index % 9]
    while True:
        rotation = view_rotation(kind, rng)
        depth = rng.uniform(0.40, 0.62)
        for reach in np.linspace(1.0, 0.0, 41):  # from the image's edge toward its middle
            u = cam["cx"] + place[0] * reach * (ps.W / 2)
            v = cam["cy"] + place[1] * reach * (ps.H / 2)
            target = depth * np.array([(u - cam["cx"]) / cam["f"], (v - cam["cy"]) / cam["f"], 1])
            origin = target - rotation @ centre_b
            if inside_both(rotation, origin):
                tilt = math.degrees(math.acos(np.clip(rotation[2, 2], -1, 1)))
                return rotation, origin, kind, tilt
        # too big at this depth and angle: draw again


def board_object(rotation, origin):
    """The card: a thin white box whose front face (z = 0) carries the black squares."""
    squares = []
    for r in range(-1, ROWS):
        for c in range(-1, COLS):
            if (r + c) % 2 == 0:  # the corner square (-1, -1) is black, as printed boards
                squares.append("box { <%.6f, %.6f, -0.01>, <%.6f, %.6f, 0.01> }"
                               % (c * SQUARE, r * SQUARE, (c + 1) * SQUARE, (r + 1) * SQUARE))
    lo, hi = card_outline()[0], card_outline()[2]
    e1, e2, n = rotation[:, 0], rotation[:, 1], rotation[:, 2]
    return ("box { <%.6f, %.6f, 0>, <%.6f, %.6f, 0.003> texture { pigment { object { union { %s } "
            "color %s color %s } } finish { ambient 0.10 diffuse 0.80 } } %s }\n"
            % (lo[0], lo[1], hi[0], hi[1], " ".join(squares), ps.WHITE, ps.INK,
               ps.frame_matrix(e1, e2, n, origin)))


def scene(rotation, origin):
    s = ["light_source { %s rgb 0.75 area_light %s, %s, 5, 5 adaptive 1 circular orient }\n"
         % (ps.pov([-0.35, -0.45, -0.10]), ps.pov([0.12, 0, 0]), ps.pov([0, 0.12, 0])),
         "light_source { %s rgb 0.5 shadowless }\n" % ps.pov([0.05, 0.0, -0.05]),
         "plane { <0,0,-1>, -0.9 texture { pigment { rgb 0.62 } finish { ambient 0.12 diffuse 0.7 } } }\n",
         board_object(rotation, origin)]
    return "".join(s)


def corner_errors(out, k, rotation, origin):
    """OpenCV's corners of view k against the projected truth, px (the project's subpixel
    window), both images; None when a board is not found."""
    truth_left = board_points() @ rotation.T + origin
    errors = []
    for cam, side in ((0, "left"), (1, "right")):
        im = cv2.imread(os.path.join(out, side, "%06d.png" % k), cv2.IMREAD_GRAYSCALE)
        flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
        found, corners = cv2.findChessboardCorners(im, (COLS, ROWS), flags=flags)
        if not found:
            return None
        corners = corners.reshape(-1, 2)
        truth = project(cam, truth_left)
        if np.dot(corners[-1] - corners[0], truth[-1] - truth[0]) < 0:
            corners = corners[::-1].copy()
        grid = corners.reshape(ROWS, COLS, 2)
        spacing = min(np.linalg.norm(np.diff(grid, axis=0), axis=2).min(),
                      np.linalg.norm(np.diff(grid, axis=1), axis=2).min())
        radius = int(np.clip(round(spacing / 3.0), 2, 11))
        criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 30, 0.01)
        corners = cv2.cornerSubPix(im, corners.reshape(-1, 1, 2).astype(np.float32),
                                   (radius, radius), (-1, -1), criteria).reshape(-1, 2)
        errors.append(np.linalg.norm(corners - truth, axis=1))
    return np.concatenate(errors)


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "tests", "data", "povray", "boards")
    count = int(sys.argv[2]) if len(sys.argv) > 2 else 40
    for sub in ("left", "right"):
        os.makedirs(os.path.join(out, sub), exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        ps.check_camera_model(tmp)
    rng = np.random.default_rng(20)
    lines, errors, redrawn = [], [], 0
    for k in range(count):
        while True:
            rotation, origin, kind, tilt = draw_pose(k, rng)
            text = scene(rotation, origin)
            for cam, side in zip(ps.CAMERAS, ("left", "right")):
                ps.render(text, cam, os.path.join(out, side, "%06d.png" % k))
            e = corner_errors(out, k, rotation, origin)
            if e is not None:
                break
            redrawn += 1  # as a user retakes a view the calibration did not find
            print("view %d: board not found (%s, tilt %.1f deg): drawn again" % (k, kind, tilt))
        errors.append(e)
        lines.append({"view": k, "kind": kind, "tilt_deg": round(tilt, 2),
                      "R": [round(float(x), 9) for x in rotation.ravel()],
                      "t": [round(float(x), 9) for x in origin]})
        print("view %d rendered (%s, tilt %.1f deg, %.3f m): corners %.4f px mean, %.4f max"
              % (k, kind, tilt, origin[2], e.mean(), e.max()))
    with open(os.path.join(out, "poses.jsonl"), "w") as f:
        f.writelines(json.dumps(line) + "\n" for line in lines)
    errors = np.concatenate(errors)
    print("%d views (%d drawn again); corners %.4f px mean, %.4f px max from the projected truth"
          % (count, redrawn, errors.mean(), errors.max()))
    if errors.max() > 0.3:
        sys.exit("corner check failed: %.4f px" % errors.max())
    print("wrote", out)


if __name__ == "__main__":
    main()
