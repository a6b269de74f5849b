// The grasp library panel: save the hand's grasp, list the saved ones with their quality,
// preview one as a ghost hand, execute one on the robot, cancel it, delete one (services
// grasps.save/list/get/execute/cancel/delete, server/app/grasp_library.h). The server owns the files and the quality; this only shows them.
import * as THREE from 'three';

const $ = (id) => document.getElementById(id);
const kGhostColour = 0x7fb8ff;

function errorText(result) {
  const error = result.body && result.body.error;
  return error ? `${error.code}: ${error.message}` : `request failed (${result.status})`;
}

function qualityText(quality) {
  if (!quality || typeof quality.epsilon !== 'number') return '–';
  return `${quality.force_closure ? 'closure' : 'open'} · ε ${quality.epsilon.toFixed(3)} · ${quality.contacts ?? 0} contacts`;
}

/**
 * Public: refresh(), save(name), preview(id), clearPreview(), execute(id), cancel(), remove(id);
 * `grasps` (the last list), `previewId`, `ghost` (the ghost hand's root, or null). Events: none.
 */
export class GraspLibrary {
  /** `app`: {call(service, args)}; `handView`: the HandView the ghost is drawn in. */
  constructor(app, handView) {
    this._app = app;
    this._view = handView;
    this.grasps = [];
    this.previewId = null;
    this.ghost = null;
    this._request = 0;
    $('btn-grasp-save').addEventListener('click', () => this.save($('grasp-name').value));
    $('btn-grasp-refresh').addEventListener('click', () => this.refresh());
    $('btn-grasp-cancel').addEventListener('click', () => this.cancel());
  }

  /** Plays grasp `id` on the robot (grasps.execute); resolves the reply body or null. */
  async execute(id) {
    const result = await this._app.call('grasps.execute', { id });
    if (!result.ok) {
      this._message(`execute: ${errorText(result)}`, 'error');
      return null;
    }
    this._message(`executing ${id} (${result.body.duration_s.toFixed(1)} s)`, 'ok');
    return result.body;
  }

  /** Stops a playing grasp where it is (grasps.cancel). */
  async cancel() {
    const result = await this._app.call('grasps.cancel', {});
    if (!result.ok) return this._message(`cancel: ${errorText(result)}`, 'error');
    this._message(result.body.cancelled ? 'cancelled' : 'nothing was playing', 'ok');
    return result.body;
  }

  /** Reloads the list (grasps.list). */
  async refresh() {
    const result = await this._app.call('grasps.list', {});
    if (!result.ok) return this._message(`list: ${errorText(result)}`, 'error');
    this.grasps = Array.isArray(result.body.grasps) ? result.body.grasps : [];
    this._render();
    return this.grasps;
  }

  /** Saves the grasp the hand holds now as `name`; resolves the saved record or null. */
  async save(name) {
    const result = await this._app.call('grasps.save', { name: String(name || '').trim() || 'grasp' });
    if (!result.ok) {
      this._message(`save: ${errorText(result)}`, 'error');
      return null;
    }
    this._message(`saved ${result.body.id}: ${qualityText(result.body.quality)}`, 'ok');
    await this.refresh();
    return result.body;
  }

  /** Shows grasp `id` as a translucent ghost hand over the live one. */
  async preview(id) {
    const request = ++this._request;
    const result = await this._app.call('grasps.get', { id });
    if (request !== this._request) return;  // a newer preview (or clear) came first
    if (!result.ok) return this._message(`preview: ${errorText(result)}`, 'error');
    this.clearPreview(false);
    const robot = this._view.robot;
    if (!robot) return this._message('preview: the hand is not loaded yet', 'error');
    this.ghost = this._makeGhost(robot);
    const state = result.body.joint_state || {};
    (state.name || []).forEach((name, i) => {
      const joint = this.ghost.joints[name];
      if (joint && !joint.isURDFMimicJoint && typeof state.position[i] === 'number') joint.setJointValue(state.position[i]);
    });
    robot.parent.add(this.ghost);
    this.previewId = id;
    this._render();
    this._view.invalidate();
  }

  /** Removes the ghost hand. */
  clearPreview(render = true) {
    if (render) this._request += 1;
    if (this.ghost) {
      this.ghost.parent?.remove(this.ghost);
      this.ghost.traverse((child) => { if (child.isMesh) child.material.dispose(); });
    }
    this.ghost = null;
    this.previewId = null;
    if (render) {
      this._render();
      this._view.invalidate();
    }
  }

  /** Deletes grasp `id` (grasps.delete) and reloads the list. */
  async remove(id) {
    const result = await this._app.call('grasps.delete', { id });
    if (!result.ok) return this._message(`delete: ${errorText(result)}`, 'error');
    if (this.previewId === id) this.clearPreview();
    this._message(`deleted ${id}`, 'ok');
    return this.refresh();
  }

  /** A copy of the robot drawn translucent, without the live hand's targets and labels. */
  _makeGhost(robot) {
    const ghost = robot.clone();
    const strays = [];
    ghost.traverse((child) => {
      if (child.isCSS2DObject || child.isLine || (child.name || '').startsWith('target:')) strays.push(child);
      else if (child.isMesh) {
        child.material = new THREE.MeshBasicMaterial({ color: kGhostColour, transparent: true, opacity: 0.3, depthWrite: false });
      }
    });
    for (const child of strays) child.parent.remove(child);
    ghost.name = 'grasp-ghost';
    return ghost;
  }

  _render() {
    const rows = this.grasps.map((g) => {
      const row = document.createElement('tr');
      row.dataset.id = g.id;
      row.className = g.id === this.previewId ? 'selected' : '';
      const name = document.createElement('td');
      name.textContent = g.name;
      name.title = `${g.id} · ${g.stamp} · ${g.object ? g.object.name : ''}`;
      const quality = document.createElement('td');
      quality.className = `grasp-quality${g.quality && g.quality.force_closure ? ' on' : ''}`;
      quality.textContent = qualityText(g.quality);
      const actions = document.createElement('td');
      const show = document.createElement('button');
      show.className = 'btn btn-small grasp-preview';
      show.textContent = g.id === this.previewId ? 'Hide' : 'Preview';
      show.addEventListener('click', () => (g.id === this.previewId ? this.clearPreview() : this.preview(g.id)));
      const run = document.createElement('button');
      run.className = 'btn btn-small control grasp-execute';
      run.textContent = 'Execute';
      run.disabled = this._app.role !== 'operator';
      run.addEventListener('click', () => this.execute(g.id));
      const remove = document.createElement('button');
      remove.className = 'btn btn-small control';
      remove.textContent = 'Delete';
      remove.disabled = this._app.role !== 'operator';
      remove.addEventListener('click', () => this.remove(g.id));
      actions.append(show, run, remove);
      row.append(name, quality, actions);
      return row;
    });
    $('grasp-list').replaceChildren(...rows);
    $('grasp-empty').hidden = rows.length > 0;
  }

  _message(text, kind) {
    const element = $('grasp-message');
    element.textContent = text;
    element.className = `message ${kind || ''}`;
  }
}
