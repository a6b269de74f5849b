// The left and right camera panes: the JPEG frames the server streams after a
// subscription to /camera/left and /camera/right, with the /vision/markers overlays
// (outline, edge count, finger name, centroid, matched pairs, epipolar residual) and the
// dark candidates the detector refused, each crossed out with why.

const kHues = { thumb: '#4ea1ff', index: '#3ecf8e', middle: '#f5b942', ring: '#ff7ab8' };
const kDefaultHue = '#e0e6ee';
const kRefusedHue = '#9aa3ad';  // refused candidates: muted, not a finger's colour
// Side of each finger's tag ([x, y], ±1): thumb below left, index above left, middle above right, ring below right.
const kTagSides = { thumb: [-1, 1], index: [-1, -1], middle: [1, -1], ring: [1, 1] };

/**
 * Splits a binary camera frame into {camera, stamp_ns, jpeg}. Layout (server/hub.h): one
 * line of JSON {"topic","camera","stamp_ns","format":"jpeg"}, a '\n' byte, the JPEG bytes.
 */
export function parseImageFrame(buffer) {
  const bytes = new Uint8Array(buffer);
  const newline = bytes.indexOf(0x0a);
  if (newline <= 0 || newline > 4096) return null;
  let header;
  try { header = JSON.parse(new TextDecoder().decode(bytes.subarray(0, newline))); } catch { return null; }
  if (!header || typeof header.camera !== 'string') return null;
  return { ...header, jpeg: bytes.subarray(newline + 1) };
}

/** Reads the per-camera marker list from a /vision/markers message. */
function markersOf(msg, camera) {
  const side = msg[camera] ?? (msg.cameras && msg.cameras[camera]);
  if (Array.isArray(side)) return side;
  if (side && Array.isArray(side.markers)) return side.markers;
  return [];
}

function imageSizeOf(msg, camera) {
  const side = msg[camera] ?? (msg.cameras && msg.cameras[camera]);
  const size = (side && !Array.isArray(side) && side.image_size) || msg.image_size;
  if (Array.isArray(size)) return { width: size[0], height: size[1] };
  if (size && size.width) return size;
  return null;
}

function toPoint(p) {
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
    this.refused = [];  // [{centre_px: [u, v], reason}]
    this.board = null;
    this.sourceSize = null;  // image size the marker coordinates refer to
  }

  setImageSize(width, height) {
    if (this.canvas.width !== width || this.canvas.height !== height) {
      this.canvas.width = width;
      this.canvas.height = height;
    }
  }

  draw() {
    const ctx = this.context;
    const { width, height } = this.canvas;
    ctx.fillStyle = '#050607';
    ctx.fillRect(0, 0, width, height);
    if (this.image) ctx.drawImage(this.image, 0, 0, width, height);
    else this._drawNoImage();
    // Line widths and text at a constant on-screen size whatever the image size.
    const scale = Math.max(1, width / (this.canvas.clientWidth || width));
    for (const marker of this.markers) this._drawMarker(marker, scale);
    for (const refusal of this.refused) this._drawRefused(refusal, scale);
    // The live board last, so no marker tag or refusal cross hides a corner while calibrating.
    this.drawnCorners = this.board && this.board.found ? this._drawBoard(scale) : 0;
  }

  /** A refused candidate: a grey cross and why ("occluded", "not on a white patch", ...). */
  _drawRefused(refusal, scale) {
    const centre = toPoint(refusal.centre_px);
    if (!centre) return;
    const ctx = this.context;
    const [cu, cv] = centre;
    const arm = 7 * scale;
    ctx.lineWidth = 2 * scale;
    ctx.strokeStyle = kRefusedHue;
    ctx.beginPath();
    ctx.moveTo(cu - arm, cv - arm); ctx.lineTo(cu + arm, cv + arm);
    ctx.moveTo(cu + arm, cv - arm); ctx.lineTo(cu - arm, cv + arm);
    ctx.stroke();
    this._drawTag([refusal.reason || 'refused'], cu, cv, [1, 1], kRefusedHue, scale);
  }

  _drawNoImage() {
    const ctx = this.context;
    ctx.fillStyle = '#3a4452';
    ctx.font = `${Math.round(this.canvas.width / 40)}px sans-serif`;
    ctx.textAlign = 'center';
    ctx.fillText(`${this.camera}: waiting for images`, this.canvas.width / 2, this.canvas.height / 2);
    ctx.textAlign = 'left';
  }

  /** Live chessboard corners (like cv::drawChessboardCorners): a coloured line per row when found. */
  _drawBoard(scale) {
    const ctx = this.context;
    const board = this.board;
    const corners = (board.corners || []).map(toPoint).filter(Boolean);
    const cols = (board.cols || corners.length) || 1;
    const rowHue = (i) => `hsl(${(Math.floor(i / cols) * 47) % 360}, 90%, 58%)`;
    ctx.lineWidth = 1.5 * scale;
    for (let i = 1; i < corners.length; i++) {
      ctx.strokeStyle = rowHue(i);
      ctx.beginPath();
      ctx.moveTo(corners[i - 1][0], corners[i - 1][1]);
      ctx.lineTo(corners[i][0], corners[i][1]);
      ctx.stroke();
    }
    corners.forEach(([u, v], i) => {
      ctx.fillStyle = rowHue(i);
      ctx.beginPath();
      ctx.arc(u, v, 3 * scale, 0, 2 * Math.PI);
      ctx.fill();
    });
    return corners.length;
  }

  _drawMarker(marker, scale) {
    const ctx = this.context;
    const hue = kHues[marker.finger] || kDefaultHue;
    const outline = (marker.outline || []).map(toPoint).filter(Boolean);
    ctx.lineWidth = 2 * scale;
    ctx.strokeStyle = hue;
    if (outline.length > 1) {
      ctx.beginPath();
      ctx.moveTo(outline[0][0], outline[0][1]);
      for (const [u, v] of outline.slice(1)) ctx.lineTo(u, v);
      ctx.closePath();
      ctx.stroke();
    }
    const centroid = toPoint(marker.centroid || marker.centroid_px);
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
    this._drawTag(lines, cu, cv, kTagSides[marker.finger] || [1, -1], hue, scale);
  }

  /** A tag beside (cu, cv), on side [sx, sy] (±1) so the four fingers' tags do not overlap. */
  _drawTag(lines, cu, cv, [sx, sy], hue, scale) {
    const ctx = this.context;
    const size = Math.round(11 * scale);
    ctx.font = `600 ${size}px sans-serif`;
    const width = Math.max(...lines.map((l) => ctx.measureText(l).width)) + 8 * scale;
    const height = lines.length * (size + 3 * scale) + 4 * scale;
    const x = sx > 0 ? cu + 14 * scale : cu - 14 * scale - width;
    const y = sy < 0 ? cv - 14 * scale - height + size : cv + 14 * scale + size;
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
    this.debug.refused = { left: [], right: [] };
    this.debug.images = { left: 0, right: 0 };
    this.frameRequested = false;
  }

  /** Size of the camera images the marker coordinates refer to (the calibration's). */
  setSourceSize(width, height) {
    for (const pane of Object.values(this.panes)) {
      pane.sourceSize = { width, height };
      pane.setImageSize(width, height);
    }
    this._requestDraw();
  }

  /** Shows one /vision/markers message. */
  setMarkers(msg) {
    const matched = msg.matched || msg.matches || msg.fingertips || [];
    for (const camera of ['left', 'right']) {
      const pane = this.panes[camera];
      pane.markers = markersOf(msg, camera);
      pane.matched = matched.filter((m) => m.detected !== false);
      const size = imageSizeOf(msg, camera);
      if (size) {
        pane.sourceSize = size;
        pane.setImageSize(size.width, size.height);
      }
      this.debug.overlays[camera] = pane.markers.map((m) => m.finger || null);
      pane.refused = (msg.refused && Array.isArray(msg.refused[camera])) ? msg.refused[camera] : [];
      this.debug.refused[camera] = pane.refused.map((r) => r.reason);
    }
    this.debug.matched = matched.filter((m) => m.detected !== false).map((m) => m.finger);
    const edges = Object.fromEntries(markersOf(msg, 'left').map((m) => [m.finger, m.edges]));
    this._updateTable(matched.map((m) => ({ edges: edges[m.finger], ...m })));
    this._requestDraw();
  }

  /** Shows the live board detection of one /calibration/board message (null clears it). */
  setBoard(msg) {
    for (const camera of ['left', 'right']) {
      const pane = this.panes[camera];
      const side = msg && msg[camera];
      pane.board = side ? { ...side, cols: Array.isArray(msg.board) ? msg.board[0] : 0 } : null;
      const size = side && Array.isArray(side.image_size) ? { width: side.image_size[0], height: side.image_size[1] } : null;
      if (size && !pane.sourceSize) {
        pane.sourceSize = size;
        pane.setImageSize(size.width, size.height);
      }
    }
    this._requestDraw();
  }

  _updateTable(matched) {
    const rows = matched.map((m) => {
      const p = m.position_m || m.position;
      const xyz = Array.isArray(p) && m.detected !== false ? p.map((v) => (Number(v) * 1000).toFixed(1)).join(', ') : '—';
      const epi = typeof m.epipolar_px === 'number' && m.detected !== false ? m.epipolar_px.toFixed(2) : '—';
      const row = document.createElement('tr');
      for (const text of [String(m.finger ?? '?'), String(m.edges ?? ''), xyz, epi]) {
        const cell = document.createElement('td');
        cell.textContent = text;
        row.append(cell);
      }
      row.cells[0].style.color = kHues[m.finger] || kDefaultHue;
      return row;
    });
    this.table.replaceChildren(...rows);
  }

  /** Decodes one binary camera frame and shows it in its pane. */
  async setImage(buffer) {
    const frame = parseImageFrame(buffer);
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
    if (!pane.sourceSize) pane.setImageSize(bitmap.width, bitmap.height);
    this.debug.images[frame.camera] += 1;
    this._requestDraw();
  }

  _requestDraw() {
    if (this.frameRequested) return;
    this.frameRequested = true;
    requestAnimationFrame(() => {
      this.frameRequested = false;
      this.panes.left.draw();
      this.panes.right.draw();
      this.debug.boardDrawn = { left: this.panes.left.drawnCorners, right: this.panes.right.drawnCorners };
      this.debug.boardDrawnCorners = {
        left: this.panes.left.drawnCorners ? this.panes.left.board.corners : [],
        right: this.panes.right.drawnCorners ? this.panes.right.board.corners : [],
      };
    });
  }
}
