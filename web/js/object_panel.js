// The Objects panel: add an object to grasp, move it, remove it. Every change is one
// config.put of the whole `scene.objects` array (the configuration form of
// server/app/scene_objects_json.h), so the server validates it as it validates a
// configuration file: a bad value is refused with one message, shown here, and nothing
// changes. The list shows the placed objects /scene's geometry carries; the page computes
// no placement of its own. The calls go over REST (GET and PUT /api/v1/config, with the
// page's session cookie: the same lease holder as its socket), not queued behind the
// socket's stream of frames.
import { rest } from './connection.js';

const $ = (id) => document.getElementById(id);
const kAxes = ['x', 'y', 'z'];

function errorText(result) {
  const error = result.body && result.body.error;
  return error ? error.message : `request failed (${result.status})`;
}

/** A number field's value, or null when it is empty or not a number (the server refuses it). */
function numberOf(id, scale = 1) {
  const text = $(id).value.trim();
  const value = Number(text);
  return text === '' || !Number.isFinite(value) ? null : value * scale;
}

function setNumber(id, value, scale = 1, digits = 1) {
  $(id).value = Number.isFinite(value) ? String(Number((value * scale).toFixed(digits))) : '';
}

function mm(values) {
  return values.map((v) => (v * 1000).toFixed(0)).join(', ');
}

/** "sphere r 25 mm", "box 40 × 30 × 20 mm", ... for the list. */
function sizeText(object) {
  switch (object.shape) {
    case 'sphere': return `r ${(object.radius_m * 1000).toFixed(0)} mm`;
    case 'box': return `${object.size_m.map((v) => (v * 1000).toFixed(0)).join(' × ')} mm`;
    case 'cylinder': return `r ${(object.radius_m * 1000).toFixed(0)} · ${(object.length_m * 1000).toFixed(0)} mm`;
    default: return object.mesh ? `${object.mesh.split('/').pop()} × ${object.mesh_scale}` : '';
  }
}

/**
 * Public: add(), apply(), nudge(axis, sign), remove(), select(index), setScene(msg), setRole();
 * `placed` (the last /scene objects), `selected` (index or -1). Events: none.
 */
export class ObjectPanel {
  /** `app`: {role, token (a Bearer token when the page has no session cookie, else '')}. */
  constructor(app) {
    this._app = app;
    this.placed = [];
    this.selected = -1;
    this._key = '';
    $('object-shape').addEventListener('change', () => this._showShapeFields());
    $('btn-object-add').addEventListener('click', () => this.add());
    $('btn-object-apply').addEventListener('click', () => this.apply());
    $('btn-object-remove').addEventListener('click', () => this.remove());
    for (const button of document.querySelectorAll('#object-nudge button')) {
      button.addEventListener('click', () => this.nudge(button.dataset.axis, Number(button.dataset.sign)));
    }
    this._showShapeFields();
    this._render();
  }

  /** Shows a /scene message's placed objects (geometry.objects) in the list. */
  setScene(scene) {
    const objects = (scene.geometry && Array.isArray(scene.geometry.objects)) ? scene.geometry.objects : [];
    const key = JSON.stringify(objects);
    if (key === this._key) return;
    this._key = key;
    this.placed = objects;
    if (this.selected >= objects.length) this.selected = -1;
    this._render();
  }

  /** Adds the object the form describes; resolves whether the server took it. */
  async add() {
    return this._change((objects) => [...objects, this._fromForm({})], (objects) => objects.length - 1, 'added');
  }

  /** Replaces the selected object by the form's (shape, size, pose, friction). */
  async apply() {
    if (this.selected < 0) return this._message('select an object in the list first', 'error');
    const index = this.selected;
    return this._change((objects) => objects.map((o, i) => (i === index ? this._fromForm(o) : o)), () => index, 'moved');
  }

  /** Moves the selected object by the step (mm) along palm axis `axis` ('x'|'y'|'z'), `sign` ±1. */
  async nudge(axis, sign) {
    if (this.selected < 0) return this._message('select an object in the list first', 'error');
    const index = this.selected;
    const step = numberOf('object-step', 0.001) ?? 0.005;
    const k = kAxes.indexOf(axis);
    return this._change((objects) => objects.map((o, i) => {
      if (i !== index) return o;
      const key = Array.isArray(o.center_m) ? 'center_m' : 'offset_m';
      const position = [...(o[key] || [0, 0, 0])];
      position[k] += sign * step;
      return { ...o, [key]: position };
    }), () => index, 'moved');
  }

  /** Removes the selected object. */
  async remove() {
    if (this.selected < 0) return this._message('select an object in the list first', 'error');
    const index = this.selected;
    return this._change((objects) => objects.filter((_, i) => i !== index), () => -1, 'removed');
  }

  /** Selects object `index` (or none, -1) and loads its configuration into the form. */
  async select(index) {
    this.selected = index;
    this._render();
    if (index < 0) return;
    const config = await rest('GET', 'config');
    const objects = config.ok ? ((config.body.scene || {}).objects || []) : [];
    if (objects[index] && this.selected === index) this._toForm(objects[index]);
  }

  /**
   * Reads the configuration's objects, changes them with `edit` and puts them back in one
   * config.put; `pick` gives the index to select afterwards. Resolves true when accepted.
   */
  async _change(edit, pick, verb) {
    const config = await rest('GET', 'config');
    if (!config.ok) return this._refused(config);
    const objects = edit((config.body.scene || {}).objects || []);
    const result = await rest('PUT', 'config', { scene: { objects } }, this._app.token);
    if (!result.ok) return this._refused(result);
    this.selected = pick(objects);
    const name = objects[this.selected] ? ` ${objects[this.selected].name}` : '';
    this._message(`${verb}${name}: ${objects.length} object${objects.length === 1 ? '' : 's'} in the scene`, 'ok');
    this._render();
    return true;
  }

  _refused(result) {
    this._message(`refused: ${errorText(result)}`, 'error');
    return false;
  }

  /** The configuration entry the form describes; keys it has no field for come from `base`. */
  _fromForm(base) {
    const shape = $('object-shape').value;
    const out = { name: $('object-name').value.trim() || shape, shape, friction: numberOf('object-friction') };
    if (base.between) out.between = base.between;
    if (shape === 'sphere' || shape === 'cylinder') out.radius_m = numberOf('object-radius', 0.001);
    if (shape === 'cylinder') out.length_m = numberOf('object-length', 0.001);
    if (shape === 'box') out.size_m = kAxes.map((a) => numberOf(`object-size-${a}`, 0.001));
    if (shape === 'mesh') {
      out.mesh = $('object-mesh').value.trim();
      out.mesh_scale = numberOf('object-mesh-scale');
    }
    out.rpy = ['roll', 'pitch', 'yaw'].map((a) => numberOf(`object-${a}`, Math.PI / 180));
    const position = kAxes.map((a) => numberOf(`object-${a}`, 0.001));
    if ($('object-anchor').value === 'palm') {
      out.center_m = position;
    } else {
      out.center_m = null;
      out.offset_m = position;
    }
    return out;
  }

  /** Shows a configuration entry (ParseSceneObjects' form) in the form. */
  _toForm(o) {
    $('object-name').value = o.name || '';
    $('object-shape').value = o.shape;
    setNumber('object-radius', o.radius_m, 1000);
    setNumber('object-length', o.length_m, 1000);
    kAxes.forEach((a, i) => setNumber(`object-size-${a}`, (o.size_m || [])[i], 1000));
    $('object-mesh').value = o.mesh || '';
    setNumber('object-mesh-scale', o.mesh_scale ?? 1, 1, 4);
    setNumber('object-friction', o.friction, 1, 3);
    ['roll', 'pitch', 'yaw'].forEach((a, i) => setNumber(`object-${a}`, (o.rpy || [0, 0, 0])[i], 180 / Math.PI));
    const palm = Array.isArray(o.center_m);
    $('object-anchor').value = palm ? 'palm' : 'fingertips';
    const position = (palm ? o.center_m : o.offset_m) || [0, 0, 0];
    kAxes.forEach((a, i) => setNumber(`object-${a}`, position[i], 1000));
    this._showShapeFields();
  }

  _showShapeFields() {
    const shape = $('object-shape').value;
    for (const element of document.querySelectorAll('#panel-objects [data-shapes]')) {
      element.hidden = !element.dataset.shapes.split(' ').includes(shape);
    }
  }

  _render() {
    const rows = this.placed.map((object, index) => {
      const row = document.createElement('tr');
      row.className = index === this.selected ? 'selected' : '';
      row.dataset.index = String(index);
      const cells = [object.name, `${object.shape} ${sizeText(object)}`,
        object.pose ? mm(object.pose.position_m) : '–', `μ ${Number(object.friction).toFixed(2)}`];
      for (const text of cells) {
        const cell = document.createElement('td');
        cell.textContent = text;
        row.append(cell);
      }
      row.addEventListener('click', () => this.select(index === this.selected ? -1 : index));
      return row;
    });
    $('object-list').replaceChildren(...rows);
    $('object-empty').hidden = rows.length > 0;
    const none = this.selected < 0;
    const operator = this._app.role === 'operator';
    for (const id of ['btn-object-apply', 'btn-object-remove']) $(id).disabled = !operator || none;
    for (const button of document.querySelectorAll('#object-nudge button')) button.disabled = !operator || none;
  }

  /** Re-enables the buttons that need a selection after a role change. */
  setRole() { this._render(); }

  _message(text, kind) {
    const element = $('object-message');
    element.textContent = text;
    element.className = `message ${kind || ''}`;
  }
}
