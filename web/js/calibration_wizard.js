// Calibration wizard: live board detection, capture pairs, coverage bars (x, y,
// size, skew, like ROS's camera calibrator), solve, RMS and epipolar errors, the
// solve's report (distortion model per camera, predicted 3D error, warnings saying
// which views to add), save, download and upload of the calibration file.

const $ = (id) => document.getElementById(id);
const kPairsWanted = 15;

function percent(value) {
  return `${Math.round(Math.max(0, Math.min(1, Number(value) || 0)) * 100)}%`;
}

function errorText(result) {
  const error = result.body && result.body.error;
  if (error) return `${error.code}: ${error.message}`;
  return `request failed (${result.status})`;
}

export class CalibrationWizard {
  constructor(app) {
    this.app = app;
    this.pairs = 0;
    this.solved = false;
    $('btn-calib-capture').addEventListener('click', () => this._capture());
    $('btn-calib-solve').addEventListener('click', () => this._solve());
    $('btn-calib-save').addEventListener('click', () => this._save());
    $('btn-calib-download').addEventListener('click', () => this._download());
    $('calib-upload').addEventListener('change', (event) => this._upload(event.target.files[0]));
    // The server detects the board live only while someone subscribes: while this panel is open.
    this.panel = $('panel-calibration');
    this.panel.addEventListener('toggle', () => this._onToggle());
    this.app.debug.liveBoards = 0;
  }

  get open() { return this.panel.open; }

  _onToggle() {
    // The wizard sits at the bottom of the sidebar: bring it into view when opened.
    if (this.open) this.panel.scrollIntoView({ block: 'start', behavior: 'instant' });
    if (this.open) this.app.subscribe('/calibration/board');
    else this.app.unsubscribe('/calibration/board');
    if (!this.open && this.app.onBoard) this.app.onBoard(null);
    if (!this.open) this.setLive(null);
  }

  /** Shows one /calibration/board message (live detection on both cameras). */
  setLive(msg) {
    const element = $('calib-detect');
    if (!msg) {
      element.textContent = 'board: not seen';
      element.className = 'detect detect-no';
      return;
    }
    const left = !!(msg.left && msg.left.found);
    const right = !!(msg.right && msg.right.found);
    this.app.debug.liveBoards += 1;
    this.app.debug.liveBoard = { left, right, stamp_ns: msg.stamp_ns, detect_ms: msg.detect_ms };
    let text = 'board: not seen by either camera';
    if (left && right) text = 'board: seen by both cameras, ready to capture';
    else if (left || right) text = `board: seen by the ${left ? 'left' : 'right'} camera only`;
    element.textContent = text;
    element.className = `detect ${left && right ? 'detect-yes' : left || right ? 'detect-part' : 'detect-no'}`;
  }

  _message(text, kind = '') {
    const element = $('calib-message');
    element.textContent = text;
    element.className = `message ${kind}`;
  }

  /** Board detection of the last capture (the server reports it per capture). */
  _setBoardSeen(found) {
    this.app.debug.boardSeen = !!found;
  }

  /** Shows pairs count, coverage and solve results from any calibration reply. */
  _showProgress(info) {
    if (info.capture && typeof info.capture === 'object') this._showProgress(info.capture);
    if (typeof info.min_pairs === 'number') this.minPairs = info.min_pairs;
    const pairs = info.pairs;
    if (typeof pairs === 'number') {
      this.pairs = pairs;
      $('calib-pairs').textContent = String(pairs);
      // Full once there are enough pairs for the coverage ROS asks for (or 3x the minimum).
      const wanted = Math.max(kPairsWanted, 3 * (this.minPairs || 0));
      $('calib-pairs-bar').style.width = percent(pairs / wanted);
    }
    const coverage = info.coverage;
    if (coverage) {
      this.app.debug.coverage = { ...coverage };
      for (const key of ['x', 'y', 'size', 'skew']) {
        if (key in coverage) $(`calib-cov-${key}`).style.width = percent(coverage[key]);
      }
      if (coverage.good_enough) this._message('coverage good enough: solve', 'ok');
    }
    // A calibration that was not solved here (known synthetic rig, file) has no RMS: not "0.000 px".
    const unsolved = info.origin && info.origin !== 'solved' && !info.rms;
    if (typeof info.rms === 'number') {
      $('calib-rms').textContent = unsolved ? `– (${info.origin})` : `${info.rms.toFixed(3)} px`;
      this.app.debug.calibrationRms = info.rms;
    }
    const epipolar = info.epipolar_error;
    if (typeof epipolar === 'number') $('calib-epi').textContent = unsolved && !epipolar ? '–' : `${epipolar.toFixed(3)} px`;
    if (typeof info.calibrated === 'boolean') {
      const origin = info.origin ? ` (${info.origin})` : '';
      $('calib-origin').textContent = info.calibrated ? `calibrated${origin}` : 'not calibrated';
    }
  }

  /** Reads the active calibration (calibration.get) once connected. */
  async refresh() {
    const result = await this.app.call('calibration.get');
    if (result.ok && result.body) {
      this._showProgress(result.body);
      return result.body;
    }
    return null;
  }

  async _capture() {
    const result = await this.app.call('calibration.capture');
    if (!result.ok) { this._message(errorText(result), 'error'); return; }
    const body = result.body || {};
    this._showProgress(body);
    const skipped = body.added === false || (typeof body.status === 'string' && body.status !== 'added');
    if (skipped) {
      this._setBoardSeen(false);
      this._message(`skipped: ${body.reason || body.status}`, 'error');
    } else {
      this._setBoardSeen(true);
      this._message(`captured pair ${this.pairs}`, 'ok');
    }
  }

  async _solve() {
    this._message('solving…');
    const result = await this.app.call('calibration.solve');
    if (!result.ok) { this._message(errorText(result), 'error'); return; }
    this._showProgress(result.body);
    this._showReport(result.body.report);
    this.solved = true;
    const baseline = typeof result.body.baseline_m === 'number' ? `, baseline ${(result.body.baseline_m * 1000).toFixed(1)} mm` : '';
    const warned = result.body.report && result.body.report.warnings && result.body.report.warnings.length;
    this._message(`solved from ${result.body.pairs_used ?? this.pairs} pairs${baseline}${warned ? ': see the warnings' : ''}`,
      warned ? 'error' : 'ok');
    this.refresh();
  }

  /** Shows calibration.solve's report: the chosen models, the predicted error, the warnings. */
  _showReport(report) {
    const list = $('calib-warnings');
    list.replaceChildren();
    if (!report || !report.cameras) return;
    this.app.debug.calibrationReport = report;
    const models = ['left', 'right'].map((camera) => (report.cameras[camera] || {}).model || '?');
    $('calib-model').textContent = models[0] === models[1] ? models[0] : `${models[0]} / ${models[1]}`;
    if (typeof report.predicted_error_mm === 'number') {
      const distance = typeof report.working_distance_m === 'number' ? ` at ${report.working_distance_m.toFixed(2)} m` : '';
      $('calib-predicted').textContent = `${report.predicted_error_mm.toFixed(2)} mm${distance}`;
      $('calib-predicted').title = report.predicted_by ? `predicted by the ${report.predicted_by}` : '';
    }
    for (const warning of report.warnings || []) {
      const item = document.createElement('li');
      item.textContent = warning;
      list.appendChild(item);
    }
  }

  async _save() {
    const result = await this.app.call('calibration.save');
    if (!result.ok) { this._message(errorText(result), 'error'); return; }
    this._message(`saved${result.body.path ? ` to ${result.body.path}` : ''}`, 'ok');
  }

  /** Downloads the active calibration as a YAML file. */
  async _download() {
    const result = await this.app.call('calibration.get');
    if (!result.ok) { this._message(errorText(result), 'error'); return; }
    const body = result.body;
    if (!body.yaml) { this._message('no calibration to download yet', 'error'); return; }
    const text = body.yaml;
    const link = document.createElement('a');
    link.href = URL.createObjectURL(new Blob([text], { type: 'application/x-yaml' }));
    link.download = 'stereo.yml';
    document.body.appendChild(link);
    link.click();
    link.remove();
    this._message('downloaded', 'ok');
  }

  async _upload(file) {
    if (!file) return;
    const text = await file.text();
    const result = await this.app.call('calibration.put', { yaml: text });
    $('calib-upload').value = '';
    if (!result.ok) { this._message(errorText(result), 'error'); return; }
    this._showProgress(result.body);
    this._message(`uploaded ${file.name}`, 'ok');
    this.refresh();
  }
}
