// Initialization: instructions, a progress bar while the hand is held still
// (from /status), and the refusal reason if the server refuses.

const $ = (id) => document.getElementById(id);

export class InitPanel {
  constructor(app) {
    this.app = app;
    $('btn-init').addEventListener('click', () => this.Initialize());
  }

  Show(text, kind = '') {
    const element = $('init-state');
    element.textContent = text;
    element.className = `message ${kind}`;
  }

  /**
   * After a source or scenario change the old initialization no longer matches what
   * the cameras see: initialize again, as the server does at start (retrying while the
   * new source has no frame yet); if refused, the panel asks for it.
   */
  async AfterSourceChange() {
    this.reinit = { started: false, seen: false, refused: '' };
    this.Attention(true);
    this.Show('source changed: initializing again, hold the hand still…');
    for (let attempt = 0; attempt < 20; attempt++) {
      const result = await this.app.Call('init');
      const code = result.body && result.body.error && result.body.error.code;
      if (result.ok) { this.reinit.started = true; return; }
      if (code !== 'no_frames') {
        const error = (result.body && result.body.error) || {};
        this.reinit.refused = error.message || error.code || String(result.status);
        this.ShowReinitNeeded();
        return;
      }
      await new Promise((resolve) => setTimeout(resolve, 150));
    }
    this.reinit.refused = 'no frames from the new source yet';
    this.ShowReinitNeeded();
  }

  ShowReinitNeeded() {
    this.Show(`source changed: press Initialize with the hand still (${this.reinit.refused})`, 'error');
  }

  /** While re-initializing after a source change: true if it handled `status`. */
  ReinitStatus(status) {
    const reinit = this.reinit;
    if (!reinit) return false;
    const flag = $('flag-initialized');
    flag.textContent = 'initialization needed';
    flag.className = 'pill pill-warn';
    if (reinit.refused) { this.ShowReinitNeeded(); return true; }
    if (!reinit.started) return true;
    if (status.initializing) {
      reinit.seen = true;
      this.Show(`source changed: hold still… ${Math.round((status.init_progress || 0) * 100)}%`);
      return true;
    }
    if (!reinit.seen) {
      // Refused on its first frame (e.g. a finger missing): never seen initializing.
      if (status.init_refusal) {
        reinit.refused = status.init_refusal;
        this.ShowReinitNeeded();
      }
      return true;
    }
    if (status.initialized) {
      this.reinit = null;
      this.Attention(false);
      flag.textContent = 'initialized';
      flag.className = 'pill pill-ok';
      return false;
    }
    reinit.refused = status.init_refusal || 'initialization did not complete';
    this.ShowReinitNeeded();
    return true;
  }

  Attention(on) {
    $('btn-init').classList.toggle('attention', on);
    $('panel-init').classList.toggle('attention', on);
    if (on) $('panel-init').open = true;
  }

  async Initialize() {
    if (this.reinit) this.reinit = { started: true, seen: false, refused: '' };
    this.Show('initializing: hold the hand still…');
    this.Report(await this.app.Call('init'));
  }

  Report(result) {
    this.app.debug.initCalls = (this.app.debug.initCalls || 0) + 1;
    if (!result.ok) {
      const error = (result.body && result.body.error) || {};
      this.Show(`refused: ${error.message || error.code || result.status}`, 'error');
      this.app.debug.initRefusal = error;
      if (this.reinit) this.reinit.refused = error.message || error.code || String(result.status);
      return;
    }
    this.app.debug.initRefusal = null;
    if (result.body && result.body.initialized) this.Show('initialized', 'ok');
  }

  /** Reads /status: initialized, initializing, init_progress, init_refusal. */
  SetStatus(status) {
    const progress = status.init_progress;
    if (typeof progress === 'number') {
      $('init-progress').style.width = `${Math.round(Math.max(0, Math.min(1, progress)) * 100)}%`;
    }
    if (status.initializing) this.app.debug.sawInitializing = true;
    this.app.debug.initState = { initialized: !!status.initialized, initializing: !!status.initializing, progress, refusal: status.init_refusal || '', reinit: this.reinit ? { ...this.reinit } : null };
    if (this.ReinitStatus(status)) return;
    if (status.initialized && !status.initializing) {
      $('init-progress').style.width = '100%';
      this.Show('initialized: the robot follows the hand', 'ok');
    } else if (status.initializing) {
      this.Show(`hold still… ${Math.round((progress || 0) * 100)}%`);
    } else if (status.init_refusal) {
      this.Show(`refused: ${status.init_refusal}`, 'error');
    } else if (!status.initialized) {
      this.Show('not initialized');
    }
  }
}
