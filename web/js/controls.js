// Operator controls: source and scenario, k_i per finger, palm rotation, clutch,
// e-stop (button and space bar), resume; the role badge and connection state.
// An observer sees every control disabled (and the server refuses them anyway).

const $ = (id) => document.getElementById(id);
const kFingers = ['thumb', 'index', 'middle', 'ring'];
const kAxes = ['roll', 'pitch', 'yaw'];

function errorText(result) {
  const error = result.body && result.body.error;
  return error ? `${error.code}: ${error.message}` : `request failed (${result.status})`;
}

function makeSlider(container, id, label, min, max, step, value, digits) {
  const name = document.createElement('label');
  name.htmlFor = id;
  name.textContent = label;
  const input = document.createElement('input');
  Object.assign(input, { type: 'range', id, min, max, step, value, disabled: true });
  input.className = 'control';
  const output = document.createElement('output');
  output.textContent = Number(value).toFixed(digits);
  input.addEventListener('input', () => { output.textContent = Number(input.value).toFixed(digits); });
  container.append(name, input, output);
  return { input, output, digits };
}

function setSlider(slider, value) {
  slider.input.value = value;
  slider.output.textContent = Number(value).toFixed(slider.digits);
}

export class Controls {
  constructor(app) {
    this.app = app;
    this.k = {};
    this.palm = {};
    this.mapping = null;
    for (const finger of kFingers) this.k[finger] = makeSlider($('k-sliders'), `k-${finger}`, finger, 0.2, 3, 0.01, 1, 2);
    for (const axis of kAxes) this.palm[axis] = makeSlider($('palm-sliders'), `palm-${axis}`, axis, -180, 180, 1, 0, 0);
    $('btn-estop').addEventListener('click', () => this._action('estop'));
    $('btn-resume').addEventListener('click', () => this._action('resume'));
    $('btn-source-apply').addEventListener('click', () => this._applySource());
    $('btn-mapping-apply').addEventListener('click', () => this._applyMapping());
    $('clutch').addEventListener('change', (event) => this._action('clutch', { engaged: event.target.checked }));
    $('source-kind').addEventListener('change', () => this._showSourceFields());
    window.addEventListener('keydown', (event) => this._onKey(event));
  }

  _message(text, kind = '') {
    const element = $('controls-message');
    element.textContent = text;
    element.className = `message ${kind}`;
  }

  _onKey(event) {
    if (event.code !== 'Space' || event.repeat) return;
    const tag = (event.target && event.target.tagName) || '';
    if (['INPUT', 'SELECT', 'TEXTAREA', 'BUTTON'].includes(tag) && event.target.type !== 'range') return;
    event.preventDefault();
    if (this.app.role === 'operator') this._action('estop');
  }

  async _action(service, args = {}) {
    const result = await this.app.call(service, args);
    if (!result.ok) this._message(`${service}: ${errorText(result)}`, 'error');
    else this._message(`${service}: done`, 'ok');
    return result;
  }

  /** Enables every control for the operator, disables them all for an observer. */
  setRole(role) {
    const operator = role === 'operator';
    for (const element of document.querySelectorAll('.control')) element.disabled = !operator;
    // Resume only means something while the e-stop is engaged.
    $('btn-resume').disabled = !operator || !this.estop;
    document.body.classList.toggle('observer', !operator);
    const badge = $('role-badge');
    badge.textContent = operator ? 'operator' : 'observer (read-only)';
    badge.dataset.role = role;
    badge.className = `pill ${operator ? 'pill-accent' : 'pill-neutral'}`;
  }

  setConnection(state, attempts) {
    const element = $('conn-state');
    element.dataset.state = state;
    const text = { open: 'connected', connecting: attempts ? `reconnecting (${attempts})` : 'connecting', closed: 'disconnected' };
    element.textContent = text[state] || state;
    element.className = `pill ${state === 'open' ? 'pill-ok' : state === 'connecting' ? 'pill-warn' : 'pill-bad'}`;
  }

  _showSourceFields() {
    const kind = $('source-kind').value;
    $('scenario-field').hidden = kind !== 'synthetic';
    $('source-arg-field').hidden = kind === 'synthetic';
  }

  /** Shows a source spec such as "synthetic:pinch" in the selects. */
  setSource(spec) {
    if (typeof spec !== 'string' || spec === this.sourceSpec) return;
    this.sourceSpec = spec;
    $('source-label').textContent = `source: ${spec}`;
    const [kind, ...rest] = spec.split(':');
    const arg = rest.join(':');
    if ([...$('source-kind').options].some((o) => o.value === kind)) $('source-kind').value = kind;
    if (kind === 'synthetic') $('source-scenario').value = arg || 'demo';
    else $('source-arg').value = arg;
    this._showSourceFields();
  }

  async _applySource() {
    const kind = $('source-kind').value;
    const spec = kind === 'synthetic' ? `synthetic:${$('source-scenario').value}` : `${kind}:${$('source-arg').value}`;
    const result = await this._action('source.put', { source: spec });
    if (result.ok) {
      this.setSource(result.body.source || spec);
      if (this.app.onSourceChanged) this.app.onSourceChanged();
    }
  }

  /** Shows a mapping: {"fingers":{NAME:{"k",...}},"R_RH":{"rpy":[r,p,y]}} (mapping.get). */
  setMapping(mapping) {
    if (!mapping || typeof mapping !== 'object') return;
    const fingers = mapping.fingers || {};
    for (const finger of kFingers) {
      const value = fingers[finger] && fingers[finger].k;
      if (typeof value === 'number') setSlider(this.k[finger], value);
    }
    const rpy = mapping.R_RH && mapping.R_RH.rpy;
    if (Array.isArray(rpy)) kAxes.forEach((axis, i) => setSlider(this.palm[axis], (rpy[i] * 180) / Math.PI));
  }

  async _applyMapping() {
    const fingers = {};
    for (const finger of kFingers) fingers[finger] = { k: Number(this.k[finger].input.value) };
    const rpy = kAxes.map((axis) => (Number(this.palm[axis].input.value) * Math.PI) / 180);
    const result = await this._action('mapping.put', { fingers, R_RH: { rpy } });
    if (result.ok) this.setMapping(result.body);
  }

  /** Reads e-stop, clutch, source and flags from /status. */
  setStatus(status) {
    const estop = !!(status.estop ?? status.e_stop);
    $('flag-estop').hidden = !estop;
    $('flag-estop').className = 'pill pill-bad';
    $('btn-estop').classList.toggle('active', estop);
    this.estop = estop;
    $('btn-resume').disabled = this.app.role !== 'operator' || !estop;
    $('btn-resume').title = estop ? 'Release the e-stop (the hand re-anchors, nothing jumps)' : 'Only after an E-STOP';
    const calibrated = !!status.calibrated;
    $('flag-calibrated').textContent = calibrated ? 'calibrated' : 'not calibrated';
    $('flag-calibrated').className = `pill ${calibrated ? 'pill-ok' : 'pill-warn'}`;
    const initialized = !!status.initialized;
    $('flag-initialized').textContent = initialized ? 'initialized' : 'not initialized';
    $('flag-initialized').className = `pill ${initialized ? 'pill-ok' : 'pill-warn'}`;
    if (typeof status.clutch === 'boolean' && document.activeElement !== $('clutch')) $('clutch').checked = status.clutch;
    if (status.source) this.setSource(status.source);
  }
}
