#!/usr/bin/python3
"""Ray-traces an independent stereo test sequence with POV-Ray (tests/data/povray/).

The project's own renderer (vision/synthetic_*) is checked here against a second one:
POV-Ray 3.7 with shading, an area light (soft shadows), adaptive antialiasing, a hand of
rounded solids, the four fingertip markers (thumb 3, index 4, middle 5, ring 6 edges: a
black regular polygon of 7.5 mm circumradius on a 22 mm white round patch, as
vision/marker_sheet prints them), dark clutter polygons on the wall and on the back of the
hand, one frame with a finger of the other hand over the index marker and one with the
index's patch over the thumb's.

Writes, in the layout `bh4-teleop render` uses (images:DIR reads it):
  OUT/left/NNNNNN.png, OUT/right/NNNNNN.png  8-bit grey, 640x480
  OUT/truth.jsonl   {"frame":N,"fingertips":{"thumb":[x,y,z],...}}, marker centres, m,
                    in the left camera's optical frame (OpenCV: x right, y down, z forward)
  OUT/frames.jsonl  {"frame":N,"stamp_ns":T,"left_stamp_ns":T,"right_stamp_ns":T} at 30 fps
  OUT/stereo.yml    the exact calibration (no distortion), the project's keys
  OUT/scenes.json   what each frame holds (occluded marker, clutter), for the test's reader

Camera model. POV-Ray's perspective camera shoots, for the pixel whose centre lies sx px
right of and sy px above the image centre, the ray direction + sx * right/|right| *
(|right|/W) + sy * up/|up| * (|up|/H). With |right| = W, |up| = H and direction =
f * z + a * x + c * (-y) (camera axes x right, y down, z forward), a point at (X, Y, Z) in
that camera lands on u = f X/Z + (W-1)/2 - a, v = f Y/Z + (H-1)/2 + c: a pinhole with fx =
fy = f, cx = (W-1)/2 - a, cy = (H-1)/2 + c. POV-Ray's axes are left-handed with y up:
a point (X, Y, Z) of the (right-handed, y-down) OpenCV frame is <X, -Y, Z> there.
The script checks this before rendering: small glowing spheres at known points (seen through
both cameras, the right one by R and T) must have their image centroid within 0.03 px of the
same spheres sampled through the pinhole model (measured: 0.013 px left, 0.011 px right).

With --hd: frames 0, 4 and 6 (written as 0, 1, 2; scenes.json names each one's scene) at 1920x1080 with the focal lengths x3 (the markers ~60 px
across, past the 40 px from which the detector refines on a 2x2 mean): the same rig seen by
cameras of three times the resolution, cx' = 3 cx + 1 and cy' = 3 cy + 1 - 180 (pixel centres
at integers; 1440 rows cropped to the middle 1080), default OUT tests/data/povray/hd.

Needs /usr/bin/povray (Debian: povray) and /usr/bin/python3 with python3-opencv. Not run by
CI: the output is committed. Usage: scripts/povray_stereo.py [--hd] [OUT] (default
tests/data/povray).
"""

import json
import math
import os
import subprocess
import sys
import tempfile

import cv2
import numpy as np

W, H = 640, 480
FPS = 30
POLYGON_R = 0.0075  # m, circumradius of the black polygon
PATCH_R = 0.011  # m, the white patch
FINGER_R = 0.0085  # m
EDGES = {"thumb": 3, "index": 4, "middle": 5, "ring": 6}

# Left camera: the reference frame. Right camera: 0.10 m to the right, turned 4 deg toward
# the left camera (toe-in), 0.6 deg of roll, a slightly different focal length and
# principal point.
CAMERAS = [
    dict(f=560.0, cx=323.25, cy=236.5, centre=np.zeros(3), rotation=np.eye(3)),
    dict(
        f=572.0,
        cx=315.8,
        cy=242.1,
        centre=np.array([0.100, 0.003, -0.002]),
        rotation=None,  # set below: columns = the camera's axes in the left frame
    ),
]


def rot_x(deg):
    a = math.radians(deg)
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def rot_y(deg):
    a = math.radians(deg)
    return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])


def rot_z(deg):
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


CAMERAS[1]["rotation"] = rot_y(-4.0) @ rot_z(0.6)


def pov(p):
    """A point or direction of the OpenCV left frame in POV-Ray's coordinates."""
    return "<%.9f, %.9f, %.9f>" % (p[0], -p[1], p[2])


def intrinsics(cam):
    return np.array([[cam["f"], 0, cam["cx"]], [0, cam["f"], cam["cy"]], [0, 0, 1.0]])


def right_from_left():
    """R, T with p_right = R p_left + T."""
    r_world_cam = CAMERAS[1]["rotation"]
    r = r_world_cam.T
    t = -r @ CAMERAS[1]["centre"]
    return r, t.reshape(3, 1)


def camera_block(cam):
    x, y, z = (cam["rotation"][:, i] for i in range(3))
    a = (W - 1) / 2.0 - cam["cx"]
    c = cam["cy"] - (H - 1) / 2.0
    direction = cam["f"] * z + a * x + c * (-y)
    return (
        "camera { perspective location %s right %s up %s direction %s }\n"
        % (pov(cam["centre"]), pov(W * x), pov(-H * y), pov(direction))
    )


def render(scene_text, cam, path, quality="scene"):
    with tempfile.NamedTemporaryFile("w", suffix=".pov", delete=False) as f:
        f.write('#version 3.7;\nglobal_settings { assumed_gamma 1.0 }\n')
        f.write(camera_block(cam))
        f.write(scene_text)
        name = f.name
    try:
        args = ["povray", "-D", "-V", "+W%d" % W, "+H%d" % H, "+Fng", "File_Gamma=1.0",
                "+I" + name, "+O" + path]
        if quality == "check":
            args += ["+A0.0", "+AM1", "+R8", "-J"]
        else:
            args += ["+A0.02", "+AM2", "+R3", "-J"]
        subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    finally:
        os.unlink(name)
    if quality != "check":  # POV-Ray writes 16-bit grey: the project's sources read 8-bit
        im = cv2.imread(path, cv2.IMREAD_UNCHANGED)
        cv2.imwrite(path, np.round(im / 257.0).astype(np.uint8), [cv2.IMWRITE_PNG_COMPRESSION, 9])


def sphere_centroid(cam, centre_in_camera, radius, samples=12):
    """Centroid (px) of the pixels' coverage by a sphere, by sampling the pinhole's rays."""
    c = centre_in_camera
    u0 = cam["f"] * c[0] / c[2] + cam["cx"]
    v0 = cam["f"] * c[1] / c[2] + cam["cy"]
    span = int(3 * cam["f"] * radius / c[2]) + 3
    offsets = (np.arange(samples) + 0.5) / samples - 0.5
    us = np.floor(u0) + np.arange(-span, span + 1)
    vs = np.floor(v0) + np.arange(-span, span + 1)
    su = (us[:, None] + offsets[None, :]).ravel()
    sv = (vs[:, None] + offsets[None, :]).ravel()
    gu, gv = np.meshgrid(su, sv)
    rays = np.stack([(gu - cam["cx"]) / cam["f"], (gv - cam["cy"]) / cam["f"], np.ones_like(gu)], -1)
    rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
    along = rays @ c
    hit = (c @ c - along**2) < radius**2
    return (gu * hit).sum() / hit.sum(), (gv * hit).sum() / hit.sum()


def check_camera_model(tmp):
    """Glowing spheres at known points land where the pinhole model of each camera (its
    intrinsics, and R, T for the right one) says: the centroid of POV-Ray's image against the
    centroid of the same sphere sampled through the model, within 0.03 px (POV-Ray's
    antialiasing samples give ~0.01 px)."""
    points = np.array([[0.0, 0.0, 0.5], [0.09, 0.06, 0.45], [-0.12, -0.08, 0.6], [0.15, -0.1, 0.4]])
    r, t = right_from_left()
    radius = 0.003
    for i, cam in enumerate(CAMERAS):
        worst = 0.0
        for p in points:
            text = ("background { rgb 0 }\nsphere { %s, %.4f pigment { rgb 1 } "
                    "finish { ambient 0 diffuse 0 emission 1 } }\n" % (pov(p), radius))
            path = os.path.join(tmp, "check.png")
            render(text, cam, path, "check")
            im = cv2.imread(path, cv2.IMREAD_UNCHANGED).astype(np.float64)
            ys, xs = np.mgrid[0 : im.shape[0], 0 : im.shape[1]]
            u, v = (im * xs).sum() / im.sum(), (im * ys).sum() / im.sum()
            in_camera = p if i == 0 else (r @ p + t.ravel())
            eu, ev = sphere_centroid(cam, in_camera, radius)
            worst = max(worst, math.hypot(u - eu, v - ev))
        print("camera %d: glowing spheres within %.4f px of the pinhole model" % (i, worst))
        if worst > 0.03:
            sys.exit("camera model check failed: %.4f px" % worst)


def palm_pose(frame):
    """camera_from_palm (rotation, origin) of each frame. Palm axes as the project's: x along
    the fingers (up in the image), y toward the thumb (left in the image), z toward the
    cameras (out of the back of the hand)."""
    base = np.column_stack([[0, -1, 0], [-1, 0, 0], [0, 0, -1]]).astype(float)
    poses = [
        (rot_x(0), [0.040, 0.060, 0.45]),
        (rot_y(15) @ rot_x(-8), [0.010, 0.070, 0.43]),
        (rot_x(22) @ rot_z(12), [0.060, 0.050, 0.48]),
        (rot_z(-18) @ rot_y(-12), [0.030, 0.080, 0.55]),
        (rot_y(8), [0.050, 0.055, 0.38]),
        (rot_x(0), [0.040, 0.060, 0.45]),
        (rot_y(5), [0.040, 0.060, 0.45]),
    ]
    rotation, origin = poses[frame]
    return rotation @ base, np.array(origin)


# Fingertip marker centres in the palm frame (m), the nail's pitch toward +x (deg) and the
# polygon's spin (deg). Frame 6 brings the index over the thumb (a pinch).
REST = {
    "index": ([0.100, 0.028, 0.000], 10, 5),
    "middle": ([0.108, 0.000, 0.002], 12, -8),
    "ring": ([0.098, -0.027, 0.000], 14, 20),
    "thumb": ([0.042, 0.078, -0.010], -5, 30),
}
KNUCKLES = {"index": [0.040, 0.026, 0.0], "middle": [0.042, 0.0, 0.0], "ring": [0.040, -0.025, 0.0],
            "thumb": [0.000, 0.035, -0.008]}


def markers_of(frame):
    r_cp, origin = palm_pose(frame)
    out = {}
    for finger, (tip, pitch, spin) in REST.items():
        tip = np.array(tip)
        if frame == 2:  # fingers curled: the nails tilt toward the cameras' y
            pitch += 18
        if frame == 6 and finger == "index":
            tip = np.array(REST["thumb"][0]) + np.array([0.005, -0.015, 0.006])
            pitch -= 10
        if frame == 6 and finger == "thumb":
            pitch += 10
        p = math.radians(pitch)
        normal_palm = np.array([math.sin(p), 0.0, math.cos(p)])
        centre = r_cp @ tip + origin
        normal = r_cp @ normal_palm
        x_cam = r_cp @ np.array([1.0, 0, 0])
        up = x_cam - x_cam.dot(normal) * normal
        up /= np.linalg.norm(up)
        s = math.radians(spin)
        up = math.cos(s) * up + math.sin(s) * np.cross(normal, up)
        out[finger] = dict(centre=centre, normal=normal, up=up,
                           knuckle=r_cp @ np.array(KNUCKLES[finger]) + origin)
    return out, r_cp, origin


def polygon_prism(edges, radius):
    pts = ["<%.6f, %.6f>" % (radius * math.cos(2 * math.pi * k / edges),
                             radius * math.sin(2 * math.pi * k / edges)) for k in range(edges + 1)]
    return "prism { linear_sweep linear_spline -1, 1, %d, %s rotate x*90 }" % (edges + 1, ", ".join(pts))


def flat_polygon(edges, radius):
    pts = ["<%.6f, %.6f, 0>" % (radius * math.cos(2 * math.pi * k / edges),
                                radius * math.sin(2 * math.pi * k / edges)) for k in range(edges + 1)]
    return "polygon { %d, %s }" % (edges + 1, ", ".join(pts))


def frame_matrix(e1, e2, n, origin):
    """POV-Ray matrix for local (x, y, z) -> OpenCV c + x e1 + y e2 + z n, then into POV axes."""
    cols = [np.array([v[0], -v[1], v[2]]) for v in (e1, e2, n, origin)]
    return "matrix <%s>" % ", ".join("%.9f" % c for col in cols for c in col)


SKIN = "texture { pigment { rgb <0.58, 0.50, 0.46> } finish { ambient 0.25 diffuse 0.75 specular 0.08 roughness 0.05 } }"
WHITE = "rgb 0.93"
INK = "rgb 0.035"


def marker_object(m, edges):
    n, e1 = m["normal"], m["up"]
    e2 = np.cross(n, e1)
    return ("disc { <0,0,0>, <0,0,1>, %.6f texture { pigment { object { %s color %s color %s } } "
            "finish { ambient 0.10 diffuse 0.80 specular 0.05 } } %s }\n"
            % (PATCH_R, polygon_prism(edges, POLYGON_R), WHITE, INK, frame_matrix(e1, e2, n, m["centre"])))


def scene_of(frame):
    markers, r_cp, origin = markers_of(frame)
    s = []
    s.append("light_source { %s rgb 0.75 area_light %s, %s, 5, 5 adaptive 1 circular orient }\n"
             % (pov([-0.35, -0.45, -0.10]), pov([0.12, 0, 0]), pov([0, 0.12, 0])))
    s.append("light_source { %s rgb 0.35 shadowless }\n" % pov([0.05, 0.0, -0.05]))
    # Wall 0.9 m away with a few darker rectangles and a dark hexagon (clutter, no white patch).
    s.append("plane { <0,0,-1>, -0.9 texture { pigment { rgb 0.62 } finish { ambient 0.12 diffuse 0.7 } } }\n")
    s.append("box { %s, %s texture { pigment { rgb 0.22 } finish { ambient 0.1 diffuse 0.7 } } }\n"
             % (pov([-0.40, -0.25, 0.895]), pov([-0.25, -0.12, 0.9])))
    s.append("box { %s, %s texture { pigment { rgb 0.32 } finish { ambient 0.1 diffuse 0.7 } } }\n"
             % (pov([0.28, 0.10, 0.895]), pov([0.36, 0.30, 0.9])))
    hexagon = ("object { %s texture { pigment { %s } finish { ambient 0.1 diffuse 0.7 } } "
               "%s }\n" % (flat_polygon(6, 0.016), INK,
                           frame_matrix([1, 0, 0], [0, 1, 0], [0, 0, -1], [-0.16, 0.14, 0.898])))
    s.append(hexagon)
    # The hand: a flattened ellipsoid palm, a forearm, fingers from knuckle to behind the nail.
    x, y, z = (r_cp[:, i] for i in range(3))
    s.append("sphere { 0, 1 scale <0.052, 0.046, 0.016> %s %s }\n"
             % (SKIN, frame_matrix(x, y, z, origin + r_cp @ np.array([0.008, 0.0, -0.012]))))
    s.append("cylinder { %s, %s, 0.034 %s }\n"
             % (pov(origin + r_cp @ np.array([-0.03, 0.0, -0.02])), pov(origin + r_cp @ np.array([-0.25, 0.0, -0.03])), SKIN))
    # A black triangle drawn on the back of the hand: dark, on skin, no white patch around it.
    s.append("object { %s texture { pigment { %s } finish { ambient 0.1 diffuse 0.7 } } %s }\n"
             % (flat_polygon(3, 0.0075), INK, frame_matrix(x, y, z, origin + r_cp @ np.array([-0.005, -0.012, 0.0045]))))
    for finger, m in markers.items():
        # The finger's axis stays at least its radius behind the patch's plane, so the finger
        # never pokes through the patch (the knuckle end is pushed back if need be).
        n = m["normal"]
        behind = m["centre"] - (FINGER_R + 0.0008) * n
        knuckle = m["knuckle"] - max(0.0, (m["knuckle"] - m["centre"]).dot(n) + FINGER_R + 0.002) * n
        s.append("sphere_sweep { linear_spline 2, %s, %.4f, %s, %.4f %s }\n"
                 % (pov(knuckle), FINGER_R, pov(behind), FINGER_R, SKIN))
        s.append(marker_object(m, EDGES[finger]))
    notes = {}
    if frame == 5:
        # A finger of the other hand, 25 mm in front of the index marker, comes in from the
        # lower right and covers the lower third of its patch and a corner of its polygon.
        m = markers["index"]
        toward = -m["centre"] / np.linalg.norm(m["centre"])
        end = m["centre"] + 0.025 * toward + np.array([0.004, 0.013, 0.0])
        s.append("sphere_sweep { linear_spline 2, %s, 0.0085, %s, 0.0085 %s }\n"
                 % (pov(end + [0.05, 0.035, 0]), pov(end), SKIN))
        notes["occluded"] = ["index"]
    if frame == 6:
        notes["occluded"] = ["thumb"]
    return "".join(s), markers, notes


def write_calibration(path):
    k1, k2 = intrinsics(CAMERAS[0]), intrinsics(CAMERAS[1])
    d = np.zeros((1, 5))
    r, t = right_from_left()
    tx = np.array([[0, -t[2, 0], t[1, 0]], [t[2, 0], 0, -t[0, 0]], [-t[1, 0], t[0, 0], 0]])
    e = tx @ r
    f = np.linalg.inv(k2).T @ e @ np.linalg.inv(k1)
    f /= f[2, 2]
    r1, r2, p1, p2, q, _, _ = cv2.stereoRectify(k1, d, k2, d, (W, H), r, t,
                                                flags=cv2.CALIB_ZERO_DISPARITY, alpha=0)
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", W)
    fs.write("image_height", H)
    for key, value in [("M1", k1), ("D1", d), ("M2", k2), ("D2", d), ("R", r), ("T", t), ("E", e),
                       ("F", f), ("R1", r1), ("R2", r2), ("P1", p1), ("P2", p2), ("Q", q)]:
        fs.write(key, np.asarray(value, dtype=np.float64))
    fs.write("rms", 0.0)
    fs.write("epipolar_error", 0.0)
    fs.write("pairs_used", 0)
    fs.write("board_cols", 9)
    fs.write("board_rows", 6)
    fs.write("square_size", 0.025)
    fs.release()


HD_FRAMES = (0, 4, 6)


def use_hd_cameras():
    """The rig at 1920x1080 with three times the focal length (see the module's text)."""
    global W, H
    W, H = 1920, 1080
    for cam in CAMERAS:
        cam["f"] *= 3
        cam["cx"] = 3 * cam["cx"] + 1
        cam["cy"] = 3 * cam["cy"] + 1 - 180


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    args = sys.argv[1:]
    hd = "--hd" in args
    args = [a for a in args if a != "--hd"]
    if hd:
        use_hd_cameras()
    out = args[0] if args else os.path.join(root, "tests", "data", "povray", *(["hd"] if hd else []))
    for sub in ("left", "right"):
        os.makedirs(os.path.join(out, sub), exist_ok=True)
    if not os.environ.get("POV_FRAMES"):
        with tempfile.TemporaryDirectory() as tmp:
            check_camera_model(tmp)
    truth, frames, notes = [], [], {}
    only = os.environ.get("POV_FRAMES")  # e.g. "0,5": re-render these frames only (iterating)
    for frame in range(7):
        if hd and frame not in HD_FRAMES:
            continue
        if only and str(frame) not in only.split(","):
            continue
        text, markers, note = scene_of(frame)
        if hd:  # numbered 0, 1, 2 (images:DIR numbers frames by position), the scene noted
            note = dict(note, povray_frame=frame)
            frame = HD_FRAMES.index(frame)
        name = "%06d.png" % frame
        for cam, side in zip(CAMERAS, ("left", "right")):
            render(text, cam, os.path.join(out, side, name))
        truth.append({"frame": frame, "fingertips": {k: [round(float(c), 9) for c in m["centre"]]
                                                     for k, m in markers.items()}})
        stamp = frame * 1_000_000_000 // FPS
        frames.append({"frame": frame, "stamp_ns": stamp, "left_stamp_ns": stamp, "right_stamp_ns": stamp})
        notes[str(frame)] = note
        print("frame %d rendered" % frame)
    if only:
        return
    with open(os.path.join(out, "truth.jsonl"), "w") as f:
        f.writelines(json.dumps(line) + "\n" for line in truth)
    with open(os.path.join(out, "frames.jsonl"), "w") as f:
        f.writelines(json.dumps(line) + "\n" for line in frames)
    with open(os.path.join(out, "scenes.json"), "w") as f:
        json.dump(notes, f, indent=1)
        f.write("\n")
    write_calibration(os.path.join(out, "stereo.yml"))
    print("wrote", out)


if __name__ == "__main__":
    main()
