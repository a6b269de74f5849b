// Initialization: instructions, a progress bar while the hand is held still
// (from /status), and the refusal reason if the server refuses.

const $ = (id) => document.getElementById(id);

export class InitPanel {
  constructor(app) {
    this.app = app;
    $('btn-init').addEventListener('click', () => this._initialize());
  }

  _show(text, kind = '') {
    const element = $('init-state');
    element.textContent = text;
    element.className = `message ${kind}`;
  }

  /**
   * After a source or scenario change the old initialization no longer matches what
   * the cameras see: initialize again, as the server does at start (retrying while the
   * new source has no frame yet); if refused, the panel asks for it.
   */
  async afterSourceChange() {
    this.reinit = { started: false, seen: false, refused: '' };
    this._attention(true);
    this._show('source changed: initializing again, hold the hand still…');
    for (let attempt = 0; attempt < 20; attempt++) {
      const result = await this.app.call('init');
      const code = result.body && result.body.error && result.body.error.code;
      if (result.ok) { this.reinit.started = true; return; }
      if (code !== 'no_frames') {
        const error = (result.body && result.body.error) || {};
        this.reinit.refused = error.message || error.code || String(result.status);
        this._showReinitNeeded();
        return;
      }
      await new Promise((resolve) => setTimeout(resolve, 150));
    }
    this.reinit.refused = 'no frames from the new source yet';
    this._showReinitNeeded();
  }

  _showReinitNeeded() {
    this._show(`source changed: press Initialize with the hand still (${this.reinit.refused})`, 'error');
  }

  /** While re-initializing after a source change: true if it handled `status`. */
  _reinitStatus(status) {
    const reinit = this.reinit;
    if (!reinit) return false;
    const flag = $('flag-initialized');
    flag.textContent = 'initialization needed';
    flag.className = 'pill pill-warn';
    if (reinit.refused) { this._showReinitNeeded(); return true; }
    if (!reinit.started) return true;
    if (status.initializing) {
      reinit.seen = true;
      this._show(`source changed: hold still… ${Math.round((status.init_progress || 0) * 100)}%`);
      return true;
    }
    if (!reinit.seen) {
      // Refused on its first frame (e.g. a finger missing): never seen initializing.
      if (status.init_refusal) {
        reinit.refused = status.init_refusal;
        this._showReinitNeeded();
      }
      return true;
    }
    if (status.initialized) {
      this.reinit = null;
      this._attention(false);
      flag.textContent = 'initialized';
      flag.className = 'pill pill-ok';
      return false;
    }
    reinit.refused = status.init_refusal || 'initialization did not complete';
    this._showReinitNeeded();
    return true;
  }

  _attention(on) {
    $('btn-init').classList.toggle('attention', on);
    $('panel-init').classList.toggle('attention', on);
    if (on) $('panel-init').open = true;
  }

  async _initialize() {
    if (this.reinit) this.reinit = { started: true, seen: false, refused: '' };
    this._show('initializing: hold the hand still…');
    this._report(await this.app.call('init'));
  }

  _report(result) {
    this.app.debug.initCalls = (this.app.debug.initCalls || 0) + 1;
    if (!result.ok) {
      const error = (result.body && result.body.error) || {};
      this._show(`refused: ${error.message || error.code || result.status}`, 'error');
      this.app.debug.initRefusal = error;
      if (this.reinit) this.reinit.refused = error.message || error.code || String(result.status);
      return;
    }
    this.app.debug.initRefusal = null;
    if (result.body && result.body.initialized) this._show('initialized', 'ok');
  }

  /** Reads /status: initialized, initializing, init_progress, init_refusal. */
  setStatus(status) {
    const progress = status.init_progress;
    if (typeof progress === 'number') {
      $('init-progress').style.width = `${Math.round(Math.max(0, Math.min(1, progress)) * 100)}%`;
    }
    if (status.initializing) this.app.debug.sawInitializing = true;
    this.app.debug.initState = { initialized: !!status.initialized, initializing: !!status.initializing, progress, refusal: status.init_refusal || '', reinit: this.reinit ? { ...this.reinit } : null };
    if (this._reinitStatus(status)) return;
    if (status.initialized && !status.initializing) {
      $('init-progress').style.width = '100%';
      this._show('initialized: the robot follows the hand', 'ok');
    } else if (status.initializing) {
      this._show(`hold still… ${Math.round((progress || 0) * 100)}%`);
    } else if (status.init_refusal) {
      this._show(`refused: ${status.init_refusal}`, 'error');
    } else if (!status.initialized) {
      this._show('not initialized');
    }
  }
}
