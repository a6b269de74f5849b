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

  async Initialize() {
    this.Show('initializing: hold the hand still…');
    const result = await this.app.Call('init');
    if (!result.ok) {
      const error = (result.body && result.body.error) || {};
      this.Show(`refused: ${error.message || error.code || result.status}`, 'error');
      this.app.debug.initRefusal = error;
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
    if (status.initializing) this.app.debug.sawInitializing = true;
    this.app.debug.initState = { initialized: !!status.initialized, initializing: !!status.initializing, progress, refusal: status.init_refusal || '' };
  }
}
