// An MCAP recording (about 2 s) of a real `bh4-teleop serve`, read back with @mcap/core (npm, Foxglove's
// own reader and writer of the format): every message, the summary's statistics and the CRCs.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { Eventually, StartServer, kToken, kWebDir } from './helpers.mjs';

const require = createRequire(path.join(kWebDir, 'package.json'));
const { McapIndexedReader, McapStreamReader } = require('@mcap/core');
const { crc32 } = require('@foxglove/crc');

let server;
let dir;

/** POSTs /api/v1/PATH with the operator token; resolves {status, body}. */
async function Post(pathname, body) {
  const response = await fetch(`${server.origin}/api/v1/${pathname}`, {
    method: 'POST',
    headers: { Authorization: `Bearer ${kToken}`, 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  return { status: response.status, body: await response.json() };
}

const Decode = (data) => JSON.parse(new TextDecoder().decode(data));

/** {width, height} of a baseline or progressive JPEG, from its SOF segment. */
function JpegSize(jpeg) {
  for (let i = 2; i + 8 < jpeg.length;) {
    assert.equal(jpeg[i], 0xff, `no JPEG marker at ${i}`);
    const marker = jpeg[i + 1];
    if (marker >= 0xc0 && marker <= 0xc2) return { height: jpeg.readUInt16BE(i + 5), width: jpeg.readUInt16BE(i + 7) };
    i += 2 + jpeg.readUInt16BE(i + 2);
  }
  throw new Error('no SOF segment');
}

/** The data of matrix `name` in an OpenCV FileStorage YAML text. */
function YamlMatrix(yaml, name) {
  const match = yaml.match(new RegExp(`${name}: !!opencv-matrix[^]*?data: \\[([^\\]]*)\\]`));
  assert.ok(match, `no ${name} in the calibration`);
  return match[1].split(',').map(Number);
}

before(async () => {
  server = await StartServer({ extra: ['--source', 'synthetic:pinch'] });
  dir = fs.mkdtempSync(path.join(os.tmpdir(), 'bh4-mcap-'));
});

after(async () => {
  if (server) await server.Stop();
  if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

test('record/start with mcap writes one MCAP file that @mcap/core reads back whole', async () => {
  const recording = path.join(dir, 'run');
  const bad = await Post('record/start', { dir: recording, mcap: 'yes' });
  assert.equal(bad.status, 400, JSON.stringify(bad.body));
  assert.equal(fs.existsSync(recording), false, 'a refused start created nothing');

  const started = await Post('record/start', { dir: recording, mcap: true });
  assert.equal(started.status, 200, JSON.stringify(started.body));
  assert.equal(started.body.mcap.path, path.join(recording, 'recording.mcap'));
  const startMs = Date.now();
  // About 2 s of frames: 25 recorded (whatever the machine's load makes the frame rate).
  await Eventually(async () => {
    const state = await (await fetch(`${server.origin}/api/v1/state`)).json();
    return state.record.frames >= 25;
  }, { timeoutMs: 60000, what: '25 recorded frames' });
  const stopped = await Post('record/stop', {});
  const stopMs = Date.now();
  assert.equal(stopped.status, 200, JSON.stringify(stopped.body));
  const again = await Post('record/start', { dir: recording, mcap: true });
  assert.equal(again.status, 400, 'a second MCAP recording never overwrites the first');
  assert.match(JSON.stringify(again.body), /recording\.mcap' exists already/);
  const frames = stopped.body.frames;
  assert.ok(frames >= 25, `only ${frames} frames recorded`);

  const bytes = new Uint8Array(fs.readFileSync(path.join(recording, 'recording.mcap')));
  assert.equal(stopped.body.mcap.bytes, bytes.length);
  // Initialize checks the magic, the footer and the summary CRC.
  const reader = await McapIndexedReader.Initialize({
    readable: {
      size: async () => BigInt(bytes.length),
      read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
    },
  });
  assert.notEqual(reader.footer.summaryCrc, 0);
  assert.ok(reader.dataSectionCrc, 'DataEnd carries a data section CRC');
  assert.equal(crc32(bytes.subarray(0, Number(reader.dataEndOffset))), reader.dataSectionCrc);
  assert.equal(reader.header.library, 'bh4-teleop');

  // Every message, every chunk's CRC checked; counts and times as the statistics say.
  const counts = new Map();
  const byTopic = new Map();
  let first = null, last = null;
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    counts.set(message.channelId, (counts.get(message.channelId) ?? 0) + 1);
    const topic = reader.channelsById.get(message.channelId).topic;
    if (!byTopic.has(topic)) byTopic.set(topic, []);
    byTopic.get(topic).push(message);
    if (first === null || message.logTime < first) first = message.logTime;
    if (last === null || message.logTime > last) last = message.logTime;
  }
  const stats = reader.statistics;
  const total = [...counts.values()].reduce((a, b) => a + b, 0);
  assert.equal(BigInt(total), stats.messageCount);
  assert.equal(BigInt(total), BigInt(stopped.body.mcap.messages));
  assert.equal(stats.channelCount, reader.channelsById.size);
  assert.equal(stats.schemaCount, reader.schemasById.size);
  assert.equal(stats.chunkCount, reader.chunkIndexes.length);
  assert.equal(stats.messageStartTime, first);
  assert.equal(stats.messageEndTime, last);
  for (const [channel, count] of counts) assert.equal(stats.channelMessageCounts.get(channel), BigInt(count));
  // Log times on the Unix epoch, inside the recording's wall-clock window (1 s slack).
  assert.ok(first >= BigInt(startMs - 1000) * 1000000n && last <= BigInt(stopMs + 1000) * 1000000n,
    `log times ${first}..${last} outside ${startMs}..${stopMs} ms`);

  // A streaming read (as `mcap cat` or a cut-off file) sees the same messages.
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(bytes);
  let streamed = 0;
  for (let record; (record = stream.nextRecord());) if (record.type === 'Message') streamed += 1;
  assert.ok(stream.done());
  assert.equal(streamed, total);

  // The topics and schemas Foxglove's panels read; one /vision/markers message a recorded frame.
  const schemaOf = (topic) => {
    const channel = [...reader.channelsById.values()].find((c) => c.topic === topic);
    assert.ok(channel, `no channel ${topic}`);
    assert.equal(channel.messageEncoding, 'json');
    const schema = reader.schemasById.get(channel.schemaId);
    assert.equal(schema.encoding, 'jsonschema');
    assert.equal(typeof JSON.parse(new TextDecoder().decode(schema.data)), 'object');
    return schema.name;
  };
  assert.equal(schemaOf('/hand/joint_states'), 'sensor_msgs/msg/JointState');
  assert.equal(schemaOf('/tf'), 'tf2_msgs/msg/TFMessage');
  assert.equal(schemaOf('/hand/fingertips'), 'visualization_msgs/msg/MarkerArray');
  assert.equal(schemaOf('/camera/left/image_raw/compressed'), 'foxglove.CompressedImage');
  assert.equal(schemaOf('/camera/right/image_raw/compressed'), 'foxglove.CompressedImage');
  assert.equal(byTopic.get('/vision/markers').length, frames);
  const lines = fs.readFileSync(path.join(recording, 'frames.jsonl'), 'utf8').trim().split('\n');
  assert.equal(lines.length, frames);

  const joint = byTopic.get('/hand/joint_states');
  assert.ok(joint.length >= frames);
  for (const message of joint) {
    const { header, name, position } = Decode(message.data);
    assert.equal(BigInt(header.stamp.sec) * 1000000000n + BigInt(header.stamp.nanosec), message.logTime);
    assert.equal(name.length, position.length);
  }
  const images = byTopic.get('/camera/left/image_raw/compressed');
  // At most one a frame, at most 10 a second: 25 frames take at least 0.8 s (30 fps).
  assert.ok(images.length >= 5, `only ${images.length} left images in ${frames} frames`);
  const image = Decode(images[0].data);
  assert.equal(image.format, 'jpeg');
  assert.equal(image.frame_id, 'camera_left_optical_frame');
  assert.equal(BigInt(image.timestamp.sec) * 1000000000n + BigInt(image.timestamp.nsec), images[0].logTime);
  const jpeg = Buffer.from(image.data, 'base64');
  assert.deepEqual([...jpeg.subarray(0, 2)], [0xff, 0xd8]);
  assert.deepEqual([...jpeg.subarray(jpeg.length - 2)], [0xff, 0xd9]);

  // camera_info describes the recorded images: their size, and K = the calibration's M1
  // scaled to it (c' = (c + 0.5) s - 0.5).
  assert.equal(schemaOf('/camera/left/camera_info'), 'sensor_msgs/msg/CameraInfo');
  assert.equal(schemaOf('/camera/right/camera_info'), 'sensor_msgs/msg/CameraInfo');
  const info = Decode(byTopic.get('/camera/left/camera_info')[0].data);
  const size = JpegSize(jpeg);
  assert.equal(info.width, size.width);
  assert.equal(info.height, size.height);
  const calibration = await (await fetch(`${server.origin}/api/v1/calibration`)).json();
  const m1 = YamlMatrix(calibration.yaml, 'M1');
  const s = size.width / calibration.image_width;
  const want = [m1[0] * s, m1[1] * s, (m1[2] + 0.5) * s - 0.5, 0, m1[4] * s, (m1[5] + 0.5) * s - 0.5, 0, 0, 1];
  want.forEach((v, i) => assert.ok(Math.abs(info.k[i] - v) < 1e-9, `k[${i}] ${info.k[i]} != ${v}`));
  assert.equal(info.header.frame_id, 'camera_left_optical_frame');
  assert.equal(info.d.length, 5);
  assert.equal(info.p.length, 12);
});
