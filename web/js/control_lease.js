// The control lease on the page (DESIGN.md §8): who holds control, take / release / grant,
// the heartbeat while this page holds it, log out; and the banner of a plain-HTTP page
// reached over the network.

const $ = (id) => document.getElementById(id);
const kPollMs = 1000;  // state poll and heartbeat period (the lease lapses after seconds)

/** The lease panel: polls control.get, heartbeats while holding, offers take/release. */
export class ControlLease {
  /** `app`: {call(service, args)}; events none. */
  constructor(app) {
    this._app = app;
    this._role = 'observer';
    this._state = null;
    this._timer = null;
    $('btn-take-control').addEventListener('click', () => this.take());
    $('btn-release-control').addEventListener('click', () => this._act('control.release'));
    $('btn-grant-control').addEventListener('click', () => this._act('control.grant'));
    $('btn-logout').addEventListener('click', () => this.logout());
    showPlaintextBanner();
  }

  /** The page's role changed (the hello): an operator asks for control at once. */
  setRole(role) {
    this._role = role;
    $('btn-logout').hidden = false;
    clearInterval(this._timer);
    this._timer = setInterval(() => this._tick(), kPollMs);
    if (role === 'operator') this.take(); else this._tick();
  }

  /** The lease state last seen ({held, holder, you, takeover_requested_by}), or null. */
  get state() { return this._state; }

  /** Takes control (free or lapsed), else asks the holder for a takeover. */
  async take() {
    const reply = await this._app.call('control.acquire', {});
    if (!reply.ok && reply.status === 409) await this._app.call('control.takeover', {});
    await this._tick(false);
  }

  /** Ends this browser's session (the cookie) and reloads as an anonymous page. */
  async logout() {
    if (this._state && this._state.you) await this._app.call('control.release', {});
    await fetch('/api/v1/session/logout', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{}' });
    window.location.replace(window.location.pathname);
  }

  async _act(service) {
    await this._app.call(service, {});
    await this._tick(false);
  }

  async _tick(heartbeat = true) {
    if (heartbeat && this._state && this._state.you) await this._app.call('control.heartbeat', {});
    const reply = await this._app.call('control.get', {});
    if (reply.ok) this._show(reply.body);
  }

  _show(state) {
    this._state = state;
    const pill = $('control-state');
    const operator = this._role === 'operator';
    let text = 'control: free';
    if (state.you) text = 'control: you';
    else if (state.held) text = `control: ${state.holder}`;
    if (state.takeover_requested_by) text += ` · ${state.takeover_requested_by} asks`;
    pill.textContent = text;
    pill.className = `pill ${state.you ? 'pill-ok' : state.held ? 'pill-warn' : 'pill-neutral'}`;
    pill.dataset.you = String(Boolean(state.you));
    $('btn-take-control').hidden = !operator || state.you;
    $('btn-release-control').hidden = !operator || !state.you;
    $('btn-grant-control').hidden = !operator || !state.you || !state.takeover_requested_by;
    document.body.dataset.control = state.you ? 'you' : state.held ? 'other' : 'free';
  }
}

/** Shows the banner when this page came over plain HTTP from another machine. */
export function showPlaintextBanner(location = window.location) {
  const local = ['localhost', '127.0.0.1', '[::1]', '::1'].includes(location.hostname);
  $('plaintext-banner').hidden = location.protocol !== 'http:' || local;
}
