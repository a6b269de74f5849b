#!/usr/bin/env python3
"""Writes palm.glb: a binary glTF 2.0 box (0.1 x 0.1 x 0.03 m, like the BH4 palm), the
.glb mesh fixture of tests/browser/hand_title_glb.test.mjs.

    make_glb.py [OUT.glb]
"""
import json
import struct
import sys

hx, hy, hz = 0.05, 0.05, 0.015
positions = [(x, y, z) for x in (-hx, hx) for y in (-hy, hy) for z in (-hz, hz)]
faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
         (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
vertex_bytes = b"".join(struct.pack("<3f", *p) for p in positions)
index_bytes = b"".join(struct.pack("<3H", *f) for f in faces)
binary = vertex_bytes + index_bytes
binary += b"\0" * (-len(binary) % 4)
gltf = {
    "asset": {"version": "2.0", "generator": "bh4-teleop tests/data/glb_hand/make_glb.py"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, "name": "palm"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3",
         "min": [-hx, -hy, -hz], "max": [hx, hy, hz]},
        {"bufferView": 1, "componentType": 5123, "count": 3 * len(faces), "type": "SCALAR"},
    ],
    "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": len(vertex_bytes), "target": 34962},
        {"buffer": 0, "byteOffset": len(vertex_bytes), "byteLength": len(index_bytes),
         "target": 34963},
    ],
    "buffers": [{"byteLength": len(binary)}],
}
text = json.dumps(gltf, separators=(",", ":")).encode()
text += b" " * (-len(text) % 4)
body = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(binary), b"BIN\0") + binary
glb = struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body
open(sys.argv[1] if len(sys.argv) > 1 else "palm.glb", "wb").write(glb)
