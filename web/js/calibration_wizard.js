// Calibration wizard: live board detection, capture pairs, coverage bars (x, y,
// size, skew, like ROS's camera calibrator), solve, RMS and epipolar errors, save,
// download and upload of the calibration file.

const $ = (id) => document.getElementById(id);
const kPairsWanted = 15;

function Percent(value) {
  return `${Math.round(Math.max(0, Math.min(1, Number(value) || 0)) * 100)}%`;
}

function ErrorText(result) {
  const error = result.body && result.body.error;
  if (error) return `${error.code}: ${error.message}`;
  return `request failed (${result.status})`;
}

export class CalibrationWizard {
  constructor(app) {
    this.app = app;
    this.pairs = 0;
    this.solved = false;
    $('btn-calib-capture').addEventListener('click', () => this.Capture());
    $('btn-calib-solve').addEventListener('click', () => this.Solve());
    $('btn-calib-save').addEventListener('click', () => this.Save());
    $('btn-calib-download').addEventListener('click', () => this.Download());
    $('calib-upload').addEventListener('change', (event) => this.Upload(event.target.files[0]));
    // The server detects the board live only while someone subscribes: while this panel is open.
    this.panel = $('panel-calibration');
    this.panel.addEventListener('toggle', () => this.OnToggle());
    this.app.debug.liveBoards = 0;
  }

  get open() { return this.panel.open; }

  OnToggle() {
    // The wizard sits at the bottom of the sidebar: bring it into view when opened.
    if (this.open) this.panel.scrollIntoView({ block: 'start', behavior: 'instant' });
    if (this.open) this.app.Subscribe('/calibration/board');
    else this.app.Unsubscribe('/calibration/board');
    if (!this.open && this.app.OnBoard) this.app.OnBoard(null);
    if (!this.open) this.SetLive(null);
  }

  /** Shows one /calibration/board message (live detection on both cameras). */
  SetLive(msg) {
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

  Message(text, kind = '') {
    const element = $('calib-message');
    element.textContent = text;
    element.className = `message ${kind}`;
  }

  /** Board detection of the last capture (the server reports it per capture). */
  SetBoardSeen(found) {
    this.app.debug.boardSeen = !!found;
  }

  /** Shows pairs count, coverage and solve results from any calibration reply. */
  ShowProgress(info) {
    if (info.capture && typeof info.capture === 'object') this.ShowProgress(info.capture);
    if (typeof info.min_pairs === 'number') this.minPairs = info.min_pairs;
    const pairs = info.pairs;
    if (typeof pairs === 'number') {
      this.pairs = pairs;
      $('calib-pairs').textContent = String(pairs);
      // Full once there are enough pairs for the coverage ROS asks for (or 3x the minimum).
      const wanted = Math.max(kPairsWanted, 3 * (this.minPairs || 0));
      $('calib-pairs-bar').style.width = Percent(pairs / wanted);
    }
    const coverage = info.coverage;
    if (coverage) {
      this.app.debug.coverage = { ...coverage };
      for (const key of ['x', 'y', 'size', 'skew']) {
        if (key in coverage) $(`calib-cov-${key}`).style.width = Percent(coverage[key]);
      }
      if (coverage.good_enough) this.Message('coverage good enough: solve', 'ok');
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
  async Refresh() {
    const result = await this.app.Call('calibration.get');
    if (result.ok && result.body) {
      this.ShowProgress(result.body);
      return result.body;
    }
    return null;
  }

  async Capture() {
    const result = await this.app.Call('calibration.capture');
    if (!result.ok) { this.Message(ErrorText(result), 'error'); return; }
    const body = result.body || {};
    this.ShowProgress(body);
    const skipped = body.added === false || (typeof body.status === 'string' && body.status !== 'added');
    if (skipped) {
      this.SetBoardSeen(false);
      this.Message(`skipped: ${body.reason || body.status}`, 'error');
    } else {
      this.SetBoardSeen(true);
      this.Message(`captured pair ${this.pairs}`, 'ok');
    }
  }

  async Solve() {
    this.Message('solving…');
    const result = await this.app.Call('calibration.solve');
    if (!result.ok) { this.Message(ErrorText(result), 'error'); return; }
    this.ShowProgress(result.body);
    this.solved = true;
    const baseline = typeof result.body.baseline_m === 'number' ? `, baseline ${(result.body.baseline_m * 1000).toFixed(1)} mm` : '';
    this.Message(`solved from ${result.body.pairs_used ?? this.pairs} pairs${baseline}`, 'ok');
    this.Refresh();
  }

  async Save() {
    const result = await this.app.Call('calibration.save');
    if (!result.ok) { this.Message(ErrorText(result), 'error'); return; }
    this.Message(`saved${result.body.path ? ` to ${result.body.path}` : ''}`, 'ok');
  }

  /** Downloads the active calibration as a YAML file. */
  async Download() {
    const result = await this.app.Call('calibration.get');
    if (!result.ok) { this.Message(ErrorText(result), 'error'); return; }
    const body = result.body;
    if (!body.yaml) { this.Message('no calibration to download yet', 'error'); return; }
    const text = body.yaml;
    const link = document.createElement('a');
    link.href = URL.createObjectURL(new Blob([text], { type: 'application/x-yaml' }));
    link.download = 'stereo.yml';
    document.body.appendChild(link);
    link.click();
    link.remove();
    this.Message('downloaded', 'ok');
  }

  async Upload(file) {
    if (!file) return;
    const text = await file.text();
    const result = await this.app.Call('calibration.put', { yaml: text });
    $('calib-upload').value = '';
    if (!result.ok) { this.Message(ErrorText(result), 'error'); return; }
    this.ShowProgress(result.body);
    this.Message(`uploaded ${file.name}`, 'ok');
    this.Refresh();
  }
}
