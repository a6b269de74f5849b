// The left and right camera panes: the JPEG frames the server streams after a
// subscription to /camera/left and /camera/right, with the /vision/markers overlays
// (outline, edge count, finger name, centroid, matched pairs, epipolar residual).

const kHues = { thumb: '#4ea1ff', index: '#3ecf8e', middle: '#f5b942', ring: '#ff7ab8' };
const kDefaultHue = '#e0e6ee';

/**
 * Splits a binary camera frame into {camera, stamp_ns, jpeg}. Layout (server/hub.h): one
 * line of JSON {"topic","camera","stamp_ns","format":"jpeg"}, a '\n' byte, the JPEG bytes.
 */
export function ParseImageFrame(buffer) {
  const bytes = new Uint8Array(buffer);
  const newline = bytes.indexOf(0x0a);
  if (newline <= 0 || newline > 4096) return null;
  let header;
  try { header = JSON.parse(new TextDecoder().decode(bytes.subarray(0, newline))); } catch { return null; }
  if (!header || typeof header.camera !== 'string') return null;
  return { ...header, jpeg: bytes.subarray(newline + 1) };
}

/** Reads the per-camera marker list from a /vision/markers message. */
function MarkersOf(msg, camera) {
  const side = msg[camera] ?? (msg.cameras && msg.cameras[camera]);
  if (Array.isArray(side)) return side;
  if (side && Array.isArray(side.markers)) return side.markers;
  return [];
}

function ImageSizeOf(msg, camera) {
  const side = msg[camera] ?? (msg.cameras && msg.cameras[camera]);
  const size = (side && !Array.isArray(side) && side.image_size) || msg.image_size;
  if (Array.isArray(size)) return { width: size[0], height: size[1] };
  if (size && size.width) return size;
  return null;
}

function Point(p) {
  if (Array.isArray(p)) return p;
  if (p && typeof p.x === 'number') return [p.x, p.y];
  if (p && typeof p.u === 'number') return [p.u, p.v];
  return null;
}

class Pane {
  constructor(canvas, camera) {
    this.canvas = canvas;
    this.camera = camera;
    this.context = canvas.getContext('2d');
    this.image = null;
    this.markers = [];
    this.matched = [];
    this.board = null;
    this.sourceSize = null;  // image size the marker coordinates refer to
  }

  SetImageSize(width, height) {
    if (this.canvas.width !== width || this.canvas.height !== height) {
      this.canvas.width = width;
      this.canvas.height = height;
    }
  }

  Draw() {
    const ctx = this.context;
    const { width, height } = this.canvas;
    ctx.fillStyle = '#050607';
    ctx.fillRect(0, 0, width, height);
    if (this.image) ctx.drawImage(this.image, 0, 0, width, height);
    else this.DrawNoImage();
    // Line widths and text at a constant on-screen size whatever the image size.
    const scale = Math.max(1, width / (this.canvas.clientWidth || width));
    if (this.board) this.DrawBoard(scale);
    for (const marker of this.markers) this.DrawMarker(marker, scale);
  }

  DrawNoImage() {
    const ctx = this.context;
    ctx.fillStyle = '#3a4452';
    ctx.font = `${Math.round(this.canvas.width / 40)}px sans-serif`;
    ctx.textAlign = 'center';
    ctx.fillText(`${this.camera}: waiting for images`, this.canvas.width / 2, this.canvas.height / 2);
    ctx.textAlign = 'left';
  }

  DrawBoard(scale) {
    const ctx = this.context;
    const corners = (this.board.corners || []).map(Point).filter(Boolean);
    ctx.fillStyle = this.board.found ? '#3ecf8e' : '#ff5d5d';
    for (const [u, v] of corners) {
      ctx.beginPath();
      ctx.arc(u, v, 2.5 * scale, 0, 2 * Math.PI);
      ctx.fill();
    }
  }

  DrawMarker(marker, scale) {
    const ctx = this.context;
    const hue = kHues[marker.finger] || kDefaultHue;
    const outline = (marker.outline || []).map(Point).filter(Boolean);
    ctx.lineWidth = 2 * scale;
    ctx.strokeStyle = hue;
    if (outline.length > 1) {
      ctx.beginPath();
      ctx.moveTo(outline[0][0], outline[0][1]);
      for (const [u, v] of outline.slice(1)) ctx.lineTo(u, v);
      ctx.closePath();
      ctx.stroke();
    }
    const centroid = Point(marker.centroid || marker.centroid_px);
    if (!centroid) return;
    const [cu, cv] = centroid;
    const arm = 6 * scale;
    ctx.beginPath();
    ctx.moveTo(cu - arm, cv); ctx.lineTo(cu + arm, cv);
    ctx.moveTo(cu, cv - arm); ctx.lineTo(cu, cv + arm);
    ctx.stroke();
    const match = this.matched.find((m) => m.finger && m.finger === marker.finger);
    if (match) {
      ctx.beginPath();
      ctx.arc(cu, cv, 11 * scale, 0, 2 * Math.PI);
      ctx.setLineDash([4 * scale, 3 * scale]);
      ctx.stroke();
      ctx.setLineDash([]);
    }
    const name = marker.finger || 'unknown';
    const lines = [`${name} (${marker.edges})`];
    if (match && typeof match.epipolar_px === 'number') lines.push(`${match.epipolar_px.toFixed(2)} px`);
    this.DrawTag(lines, cu + 14 * scale, cv - 14 * scale, hue, scale);
  }

  DrawTag(lines, x, y, hue, scale) {
    const ctx = this.context;
    const size = Math.round(11 * scale);
    ctx.font = `600 ${size}px sans-serif`;
    const width = Math.max(...lines.map((l) => ctx.measureText(l).width)) + 8 * scale;
    const height = lines.length * (size + 3 * scale) + 4 * scale;
    ctx.fillStyle = 'rgba(10, 12, 15, 0.78)';
    ctx.fillRect(x, y - size, width, height);
    ctx.fillStyle = hue;
    lines.forEach((line, i) => ctx.fillText(line, x + 4 * scale, y + i * (size + 3 * scale)));
  }
}

export class CameraPanes {
  constructor(leftCanvas, rightCanvas, table, debug) {
    this.panes = { left: new Pane(leftCanvas, 'left'), right: new Pane(rightCanvas, 'right') };
    this.table = table;
    this.debug = debug;
    this.debug.overlays = { left: [], right: [] };
    this.debug.images = { left: 0, right: 0 };
    this.frameRequested = false;
  }

  /** Size of the camera images the marker coordinates refer to (the calibration's). */
  SetSourceSize(width, height) {
    for (const pane of Object.values(this.panes)) {
      pane.sourceSize = { width, height };
      pane.SetImageSize(width, height);
    }
    this.RequestDraw();
  }

  /** Shows one /vision/markers message. */
  SetMarkers(msg) {
    const matched = msg.matched || msg.matches || msg.fingertips || [];
    for (const camera of ['left', 'right']) {
      const pane = this.panes[camera];
      pane.markers = MarkersOf(msg, camera);
      pane.matched = matched.filter((m) => m.detected !== false);
      const side = msg[camera] ?? (msg.cameras && msg.cameras[camera]);
      pane.board = (side && side.board) || (msg.board && msg.board[camera]) || null;
      const size = ImageSizeOf(msg, camera);
      if (size) {
        pane.sourceSize = size;
        pane.SetImageSize(size.width, size.height);
      }
      this.debug.overlays[camera] = pane.markers.map((m) => m.finger || null);
    }
    this.debug.matched = matched.filter((m) => m.detected !== false).map((m) => m.finger);
    const edges = Object.fromEntries(MarkersOf(msg, 'left').map((m) => [m.finger, m.edges]));
    this.UpdateTable(matched.map((m) => ({ edges: edges[m.finger], ...m })));
    this.RequestDraw();
  }

  UpdateTable(matched) {
    const rows = matched.map((m) => {
      const p = m.position_m || m.position;
      const xyz = Array.isArray(p) && m.detected !== false ? p.map((v) => (v * 1000).toFixed(1)).join(', ') : '—';
      const epi = typeof m.epipolar_px === 'number' && m.detected !== false ? m.epipolar_px.toFixed(2) : '—';
      const hue = kHues[m.finger] || kDefaultHue;
      return `<tr><td style="color:${hue}">${m.finger ?? '?'}</td><td>${m.edges ?? ''}</td><td>${xyz}</td><td>${epi}</td></tr>`;
    });
    this.table.innerHTML = rows.join('');
  }

  /** Decodes one binary camera frame and shows it in its pane. */
  async SetImage(buffer) {
    const frame = ParseImageFrame(buffer);
    if (!frame || !this.panes[frame.camera]) return;
    const pane = this.panes[frame.camera];
    let bitmap;
    try {
      bitmap = await createImageBitmap(new Blob([frame.jpeg], { type: 'image/jpeg' }));
    } catch {
      return;
    }
    if (pane.image && pane.image.close) pane.image.close();
    pane.image = bitmap;
    if (!pane.sourceSize) pane.SetImageSize(bitmap.width, bitmap.height);
    this.debug.images[frame.camera] += 1;
    this.RequestDraw();
  }

  RequestDraw() {
    if (this.frameRequested) return;
    this.frameRequested = true;
    requestAnimationFrame(() => {
      this.frameRequested = false;
      this.panes.left.Draw();
      this.panes.right.Draw();
    });
  }
}
