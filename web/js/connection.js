// WebSocket to /ws (rosbridge v2, DESIGN.md §7: the page subscribes to each topic it shows)
// with automatic reconnect, and a REST helper that adds the operator's Bearer token.

/**
 * The token the page was opened with: after '#' (#token=..., never sent to a server or a
 * proxy), or ?token=... of an older link; '' if none.
 */
export function tokenFromUrl(location = window.location) {
  const fragment = new URLSearchParams(location.hash.replace(/^#/, ''));
  return fragment.get('token') || new URLSearchParams(location.search).get('token') || '';
}

/**
 * Exchanges `token` for an HttpOnly session cookie (POST /api/v1/session/login) and takes the
 * token out of the address bar. Resolves {ok, role, status, message}.
 */
export async function startSession(token) {
  const result = await rest('POST', 'session/login', { token });
  const url = new URL(window.location.href);
  url.hash = '';
  url.searchParams.delete('token');
  window.history.replaceState(null, '', url.pathname + url.search);
  const error = result.body && result.body.error;
  return { ok: result.ok, role: result.ok ? result.body.role : null, status: result.status, message: error ? error.message : '' };
}

/** Calls REST `method /api/v1/path`; resolves {status, ok, body} (body JSON or text). */
export async function rest(method, path, body, token, contentType = 'application/json') {
  const headers = {};
  if (token) headers.Authorization = `Bearer ${token}`;
  let payload;
  if (body !== undefined) {
    headers['Content-Type'] = contentType;
    payload = contentType === 'application/json' ? JSON.stringify(body) : body;
  }
  const response = await fetch(`/api/v1/${path}`, { method, headers, body: payload });
  const text = await response.text();
  let parsed = text;
  if ((response.headers.get('Content-Type') || '').includes('json')) {
    try { parsed = JSON.parse(text); } catch { parsed = text; }
  }
  return { status: response.status, ok: response.ok, body: parsed };
}

/** Maps a service name (server/controller.h) to its REST method and path. */
export function serviceToRest(service) {
  const parts = service.split('.');
  const last = parts[parts.length - 1];
  if (last === 'get') return { method: 'GET', path: parts.slice(0, -1).join('/') };
  if (last === 'put') return { method: 'PUT', path: parts.slice(0, -1).join('/') };
  return { method: 'POST', path: parts.join('/') };
}

/**
 * One WebSocket session that reconnects by itself. Events (EventTarget):
 *  'state'   detail {state: 'connecting'|'open'|'closed', attempts}
 *  'publish' detail {topic, msg, raw}
 *  'binary'  detail {data: ArrayBuffer}
 *  'error'   detail {error}  (an unsolicited rosbridge status error from the server)
 */
export class Connection extends EventTarget {
  constructor({ token = '', topics = [], path = '/ws' } = {}) {
    super();
    this.token = token;
    this.topics = new Set(topics);
    this.path = path;
    this.ws = null;
    this.state = 'closed';
    this.attempts = 0;
    this.nextId = 1;
    this.pending = new Map();
    this.retryTimer = null;
  }

  /** Opens the socket (and keeps reopening it after every close). */
  connect() {
    clearTimeout(this.retryTimer);
    const scheme = window.location.protocol === 'https:' ? 'wss' : 'ws';
    const query = this.token ? `?token=${encodeURIComponent(this.token)}` : '';
    this._setState('connecting');
    const ws = new WebSocket(`${scheme}://${window.location.host}${this.path}${query}`);
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    ws.onopen = () => {
      this.attempts = 0;
      this._setState('open');
      for (const topic of this.topics) this._send({ op: 'subscribe', topic });
    };
    ws.onmessage = (event) => this._onMessage(event.data);
    ws.onclose = () => {
      if (this.ws !== ws) return;
      this.ws = null;
      this._failPending('connection closed');
      this._setState('closed');
      this.attempts += 1;
      const delay = Math.min(4000, 250 * 2 ** Math.min(this.attempts, 4));
      this.retryTimer = setTimeout(() => this.connect(), delay);
    };
    ws.onerror = () => {};
  }

  /** Subscribes to `topic` now (if open) and after every reconnect. */
  subscribe(topic) {
    this.topics.add(topic);
    if (this.state === 'open') this._send({ op: 'subscribe', topic });
  }

  /** Unsubscribes from `topic` now (if open) and after every reconnect. */
  unsubscribe(topic) {
    this.topics.delete(topic);
    if (this.state === 'open') this._send({ op: 'unsubscribe', topic });
  }

  /** Calls a service over the socket; resolves {status, ok, body} like rest(). */
  call(service, args = {}) {
    if (this.state !== 'open') {
      const { method, path } = serviceToRest(service);
      const hasBody = method !== 'GET';
      return rest(method, path, hasBody ? args : undefined, this.token);
    }
    const id = this.nextId++;
    return new Promise((resolve) => {
      const timer = setTimeout(() => {
        this.pending.delete(id);
        resolve({ status: 0, ok: false, body: { error: { code: 'timeout', message: `${service}: no reply` } } });
      }, 15000);
      this.pending.set(id, { resolve, timer });
      this._send({ op: 'call_service', service, args, id });
    });
  }

  _send(object) {
    if (this.ws && this.ws.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(object));
  }

  _setState(state) {
    this.state = state;
    this.dispatchEvent(new CustomEvent('state', { detail: { state, attempts: this.attempts } }));
  }

  _failPending(message) {
    for (const [id, entry] of this.pending) {
      clearTimeout(entry.timer);
      entry.resolve({ status: 0, ok: false, body: { error: { code: 'disconnected', message } } });
      this.pending.delete(id);
    }
  }

  _onMessage(data) {
    if (typeof data !== 'string') {
      this.dispatchEvent(new CustomEvent('binary', { detail: { data } }));
      return;
    }
    let message;
    try { message = JSON.parse(data); } catch { return; }
    if (message.op === 'publish') {
      this.dispatchEvent(new CustomEvent('publish', { detail: { topic: message.topic, msg: message.msg, raw: data } }));
    } else if (message.op === 'service_response' || (message.op === 'status' && this.pending.has(message.id))) {
      this._resolve(message);
    } else if (message.op === 'status' && message.level === 'error') {
      this.dispatchEvent(new CustomEvent('error', { detail: { error: message.error } }));
    } else {
      this.dispatchEvent(new CustomEvent(message.op || 'message', { detail: message }));
    }
  }

  _resolve(message) {
    const entry = this.pending.get(message.id);
    if (!entry) return;
    clearTimeout(entry.timer);
    this.pending.delete(message.id);
    if (message.op === 'status') {
      entry.resolve({ status: 400, ok: false, body: { error: message.error || { code: 'error', message: message.msg } } });
    } else if (message.result === true) {
      entry.resolve({ status: message.status || 200, ok: true, body: message.values ?? {} });
    } else {
      // rosbridge: result false, values the reason; the server adds the error code beside it.
      const error = message.error || { code: 'failed', message: String(message.values) };
      entry.resolve({ status: message.status || 400, ok: false, body: { error } });
    }
  }
}
