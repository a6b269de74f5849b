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
  }

  Message(text, kind = '') {
    const element = $('calib-message');
    element.textContent = text;
    element.className = `message ${kind}`;
  }

  /** Live state from /status (calibration block) or /vision/markers (board corners). */
  SetBoardSeen(found) {
    const element = $('calib-detect');
    element.textContent = found ? 'board: detected in both images' : 'board: not seen';
    element.className = `detect ${found ? 'detect-yes' : 'detect-no'}`;
    this.app.debug.boardSeen = !!found;
  }

  SetStatus(status) {
    const calibration = status.calibration;
    if (calibration && typeof calibration === 'object') {
      if ('board_found' in calibration || 'board_detected' in calibration) {
        this.SetBoardSeen(calibration.board_found ?? calibration.board_detected);
      }
      this.ShowProgress(calibration);
    }
  }

  /** Shows pairs count, coverage and solve results from any calibration reply. */
  ShowProgress(info) {
    const pairs = info.pairs ?? info.pairs_captured ?? info.captured;
    if (typeof pairs === 'number') {
      this.pairs = pairs;
      $('calib-pairs').textContent = String(pairs);
      const wanted = info.pairs_wanted ?? info.pairs_needed ?? kPairsWanted;
      $('calib-pairs-bar').style.width = Percent(pairs / wanted);
    }
    const coverage = info.coverage;
    if (coverage) {
      for (const key of ['x', 'y', 'size', 'skew']) {
        if (key in coverage) $(`calib-cov-${key}`).style.width = Percent(coverage[key]);
      }
    }
    if (typeof info.rms === 'number') {
      $('calib-rms').textContent = `${info.rms.toFixed(3)} px`;
      this.app.debug.calibrationRms = info.rms;
    }
    const epipolar = info.epipolar_error ?? info.epipolar_px;
    if (typeof epipolar === 'number') $('calib-epi').textContent = `${epipolar.toFixed(3)} px`;
  }

  async Capture() {
    const result = await this.app.Call('calibration.capture');
    if (!result.ok) { this.Message(ErrorText(result), 'error'); return; }
    this.ShowProgress(result.body);
    this.Message(`captured pair ${this.pairs}`, 'ok');
  }

  async Solve() {
    this.Message('solving…');
    const result = await this.app.Call('calibration.solve');
    if (!result.ok) { this.Message(ErrorText(result), 'error'); return; }
    this.ShowProgress(result.body);
    this.solved = true;
    this.Message(`solved from ${result.body.pairs_used ?? this.pairs} pairs`, 'ok');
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
    const text = typeof body === 'string' ? body : (body.yaml ?? JSON.stringify(body, null, 2));
    const link = document.createElement('a');
    link.href = URL.createObjectURL(new Blob([text], { type: 'application/x-yaml' }));
    link.download = typeof body === 'string' || body.yaml ? 'stereo.yml' : 'stereo.json';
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
  }
}
