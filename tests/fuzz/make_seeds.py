#!/usr/bin/env python3
"""Writes the seed corpora of tests/fuzz/corpus/<target>/ (run from anywhere; idempotent).

Seeds are small valid (and a few invalid) inputs in each target's input format; see the
comment at the top of each tests/fuzz/<target>_fuzz.cpp.
"""
import json
import pathlib
import re
import struct
import zlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
CORPUS = ROOT / "tests" / "fuzz" / "corpus"
DATA = ROOT / "tests" / "data"


def write(target, name, data):
    folder = CORPUS / target
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(data if isinstance(data, bytes) else data.encode())


def calibration_fields():
    """The OpenCV doc calibration as (scalars, matrices) parsed from its YAML."""
    text = (DATA / "calib_opencv_doc.yml").read_text()
    scalars, matrices = {}, {}
    for m in re.finditer(r"^(\w+): !!opencv-matrix\s+rows: (\d+)\s+cols: (\d+)\s+dt: d\s+data: \[([^\]]*)\]",
                         text, re.M):
        matrices[m.group(1)] = (int(m.group(2)), int(m.group(3)),
                                [float(v) for v in m.group(4).replace("\n", " ").split(",")])
    for m in re.finditer(r"^(\w+): ([-0-9.e+]+)\s*$", text, re.M):
        scalars[m.group(1)] = m.group(2)
    return text, scalars, matrices


def calibration_xml(scalars, matrices):
    out = ['<?xml version="1.0"?>', "<opencv_storage>"]
    for k, v in scalars.items():
        out.append(f"<{k}>{v}</{k}>")
    for k, (rows, cols, data) in matrices.items():
        out.append(f'<{k} type_id="opencv-matrix"><rows>{rows}</rows><cols>{cols}</cols><dt>d</dt>'
                   f"<data>{' '.join(repr(x) for x in data)}</data></{k}>")
    out.append("</opencv_storage>")
    return "\n".join(out) + "\n"


def calibration_json(scalars, matrices):
    j = {k: (float(v) if "." in v or "e" in v else int(v)) for k, v in scalars.items()}
    for k, (rows, cols, data) in matrices.items():
        j[k] = {"type_id": "opencv-matrix", "rows": rows, "cols": cols, "dt": "d", "data": data}
    return json.dumps(j, indent=1) + "\n"


def png(width, height, value):
    raw = b"".join(b"\x00" + bytes([value]) * width for _ in range(height))
    chunk = lambda kind, body: (struct.pack(">I", len(body)) + kind + body +
                                struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def pgm(width, height):
    return f"P5 {width} {height} 255\n".encode() + bytes((x * 7) % 256 for x in range(width * height))


def main():
    yaml, scalars, matrices = calibration_fields()
    xml, cjson = calibration_xml(scalars, matrices), calibration_json(scalars, matrices)

    # calibration: byte 0 % 4: 0 from string, 1 .yml file, 2 .xml file, 3 .json file.
    write("calibration", "yaml_string", b"\x00" + yaml.encode())
    write("calibration", "yaml_file", b"\x01" + yaml.encode())
    write("calibration", "xml_file", b"\x02" + xml.encode())
    write("calibration", "json_file", b"\x03" + cjson.encode())
    write("calibration", "xml_string", b"\x00" + xml.encode())
    write("calibration", "json_string", b"\x00" + cjson.encode())
    write("calibration", "missing_key", b"\x00" + yaml.split("R:")[0].encode())

    # urdf: byte 0 % 3: 0 BH4 fingers, 1 no fingers, 2 one finger on the last link.
    write("urdf", "bh4", b"\x00" + (ROOT / "urdf" / "bh4.urdf").read_bytes())
    write("urdf", "redundant", b"\x01" + (DATA / "redundant_hand.urdf").read_bytes())
    write("urdf", "allegro", b"\x01" + (DATA / "allegro_hand_right.urdf").read_bytes())
    small = """<robot name="r"><link name="base"/><link name="a"/><link name="tip"/>
<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.05" rpy="0 0 0"/>
<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="j2" type="revolute"><parent link="a"/><child link="tip"/><origin xyz="0 0 0.04"/>
<axis xyz="0 1 0"/><limit lower="0" upper="1.5" effort="1" velocity="1"/><mimic joint="j1" multiplier="0.5" offset="0.1"/></joint>
</robot>
"""
    write("urdf", "mimic_chain", b"\x02" + small.encode())
    write("urdf", "prismatic_continuous", b"\x02" + small.replace('type="revolute"', 'type="continuous"', 1)
          .replace('type="revolute"', 'type="prismatic"').replace('<mimic joint="j1" multiplier="0.5" offset="0.1"/>', "")
          .encode())
    write("urdf", "cycle", b"\x02" + small.replace('<parent link="base"/><child link="a"/>',
                                                    '<parent link="tip"/><child link="a"/>').encode())

    # config: a --config file.
    write("config", "allegro", (DATA / "allegro_config.json").read_bytes())
    write("config", "empty_object", b"{}\n")
    full = {
        "fingers": {"thumb": {"tip_link": "thumb_tip", "marker_edges": 3, "human_length_m": 0.06, "k": None},
                    "index": {"k": 1.1, "human_length_m": 0.075}},
        "palm": {"palm_from_camera": {"translation_m": [0.0, 0.02, 0.45], "rpy": [3.14159, 0, 0]},
                 "R_RH": {"rpy": [0, 0, 0.1]}},
        "init": {"frames": 20, "max_spread_m": 0.01},
        "filter": {"enabled": True, "min_cutoff_hz": 1.0, "beta": 0.05, "d_cutoff_hz": 1.0},
        "safety": {"lost_timeout_s": 0.5, "stale_timeout_s": 0.2, "max_dt_s": 0.1, "velocity_scale": 1.0,
                   "default_velocity": 2.0, "workspace_tolerance_m": 0.01},
        "scene": {"button": {"top_center_m": [0.0, 0.06, 0.1], "push_axis": [0, 0, -1], "finger": "index",
                             "offset_m": 0.0, "half_width_m": 0.01, "travel_m": 0.004, "threshold_m": 0.002},
                  "pinch": {"fingers": ["thumb", "index"], "threshold_m": 0.015}},
    }
    write("config", "all_keys", json.dumps(full, indent=1))
    write("config", "rotation_rows", json.dumps({"palm": {"camera_from_palm": {
        "translation_m": [0, 0, 0.4], "rotation": [[1, 0, 0], [0, -1, 0], [0, 0, -1]]},
        "R_RH": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}))
    write("config", "bad_key", b'{"fingers":{"index":{"k":"x"}},"foo":1}')

    # ws_message: byte 0 bit 0 text frame, bit 1 operator; messages split by "\n--\n".
    def ws(flags, *messages):
        return bytes([flags]) + "\n--\n".join(
            m if isinstance(m, str) else json.dumps(m) for m in messages).encode()
    write("ws_message", "subscribe", ws(1, {"op": "subscribe", "topic": "/camera/left", "id": 1},
                                        {"op": "unsubscribe", "topic": "/scene"}))
    write("ws_message", "state_get", ws(1, {"op": "call_service", "service": "state.get", "id": "a"}))
    write("ws_message", "observer_forbidden", ws(1, {"op": "call_service", "service": "estop", "id": 2}))
    write("ws_message", "config_put", ws(3, {"op": "call_service", "service": "config.put",
                                             "args": {"filter": {"beta": 0.1}}, "id": 3},
                                         {"op": "call_service", "service": "config.get"}))
    write("ws_message", "mapping_put", ws(3, {"op": "call_service", "service": "mapping.put",
                                              "args": {"fingers": {"index": {"k": 1.2}}}}))
    write("ws_message", "clutch_estop", ws(3, {"op": "call_service", "service": "clutch", "args": {"engaged": True}},
                                           {"op": "call_service", "service": "estop"},
                                           {"op": "call_service", "service": "resume"}))
    write("ws_message", "calibration_put", ws(3, {"op": "call_service", "service": "calibration.put",
                                                  "args": {"yaml": yaml}, "id": 9},
                                              {"op": "call_service", "service": "init"}))
    write("ws_message", "record", ws(3, {"op": "call_service", "service": "record.start", "args": {"dir": "rec"}},
                                     {"op": "call_service", "service": "record.stop"}))
    write("ws_message", "source", ws(3, {"op": "call_service", "service": "source.put",
                                         "args": {"source": "images:quiet"}},
                                     {"op": "call_service", "service": "source.get"}))
    write("ws_message", "bad", ws(1, "{\"op\":", "[1,2]", {"op": 5}, {"op": "nope"}, "\xff\xfe"))
    write("ws_message", "binary", b"\x00" + b'{"op":"subscribe","topic":"/status"}')

    # rest_body: byte 0 % 16 picks the route (bit 6: Content-Type application/json).
    routes = ["config", "mapping", "source", "calibration", "capture", "solve", "save", "init", "estop",
              "resume", "clutch", "record_start", "record_stop", "state", "config_get", "calibration_get"]
    bodies = {
        "config": json.dumps({"filter": {"beta": 0.2}, "safety": {"lost_timeout_s": 0.3}}),
        "mapping": json.dumps({"fingers": {"thumb": {"k": None, "human_length_m": 0.07}}}),
        "source": json.dumps({"source": "images:quiet"}),
        "calibration": yaml,
        "capture": "", "solve": "{}", "save": json.dumps({"path": "x.yml"}), "init": "", "estop": "",
        "resume": "{}", "clutch": json.dumps({"engaged": False}), "record_start": json.dumps({"dir": "rec"}),
        "record_stop": "", "state": "", "config_get": "", "calibration_get": "",
    }
    for i, name in enumerate(routes):
        write("rest_body", name, bytes([i]) + bodies[name].encode())
    write("rest_body", "calibration_json", bytes([3 | 0x40]) + json.dumps({"yaml": cjson}).encode())
    write("rest_body", "not_object", bytes([0]) + b"[1,2,3]")

    # http_request: raw HTTP/1.1 bytes.
    auth = "Authorization: Bearer fuzz-token\r\n"
    body = json.dumps({"filter": {"beta": 0.2}})
    requests = {
        "index": "GET / HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n\r\n",
        "js": "GET /js/app.js HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
        "node_module": "HEAD /node_modules/three/package.json HTTP/1.1\r\nHost: x\r\n\r\n",
        "traversal": "GET /../../etc/passwd HTTP/1.1\r\nHost: x\r\n\r\nGET /%2e%2e/%2e%2e/etc/passwd HTTP/1.1\r\n\r\n",
        "state": "GET /api/v1/state?x=1 HTTP/1.1\r\nHost: x\r\n\r\n",
        "config_put": f"PUT /api/v1/config HTTP/1.1\r\nHost: x\r\n{auth}Content-Type: application/json\r\n"
                      f"Content-Length: {len(body)}\r\n\r\n{body}",
        "chunked": f"POST /api/v1/clutch HTTP/1.1\r\nHost: x\r\n{auth}Transfer-Encoding: chunked\r\n\r\n"
                   "10\r\n{\"engaged\":true}\r\n0\r\n\r\n",
        "no_token": "POST /api/v1/estop HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\n\r\n",
        "ws_upgrade": "GET /ws?token=fuzz-token HTTP/1.1\r\nHost: 127.0.0.1:8080\r\nUpgrade: websocket\r\n"
                      "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                      "Sec-WebSocket-Version: 13\r\nOrigin: http://evil.example\r\n\r\n",
        "metrics_healthz": "GET /metrics HTTP/1.1\r\nHost: x\r\n\r\nGET /healthz HTTP/1.1\r\nHost: x\r\n\r\n",
        "robot_files": "GET /api/v1/robot/urdf HTTP/1.1\r\nHost: x\r\n\r\n"
                       "GET /api/v1/robot/files/meshes/palm.stl HTTP/1.1\r\nHost: x\r\n\r\n",
        "method_not_allowed": "DELETE /api/v1/config HTTP/1.1\r\nHost: x\r\n\r\n",
    }
    for name, text in requests.items():
        write("http_request", name, text)

    # image_folder: frames.jsonl \n==\n truth.jsonl \n==\n names \n==\n image \n==\n right image.
    sep = b"\n==\n"
    frames = b'{"frame":0,"stamp_ns":0}\n{"frame":1,"stamp_ns":33333333}\n'
    truth = b'{"frame":0,"fingertips":{"thumb":[0.01,0.02,0.4],"index":[0,0,0.41]}}\n'
    write("image_folder", "default", b"")
    write("image_folder", "stamps_truth", frames + sep + truth)
    write("image_folder", "two_pairs", frames + sep + sep + b"000000.png\n000001.png" + sep + png(8, 6, 120))
    write("image_folder", "names_non_numeric", sep + sep + b"a.png\nb.pgm" + sep + pgm(5, 4))
    write("image_folder", "size_mismatch", sep + sep + b"7.png" + sep + png(8, 6, 1) + sep + png(9, 6, 1))
    write("image_folder", "bad_jsonl", b'{"frame":"x"}\n' + sep + b"[1]\n")
    write("image_folder", "corrupt_image", sep + sep + b"1.png" + sep + png(4, 4, 3)[:40])


if __name__ == "__main__":
    main()
