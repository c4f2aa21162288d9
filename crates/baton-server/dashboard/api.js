// Talking to the server: calls, the snapshots, the event stream, the backoff between tries
// and the connection state. Every call carries the signed-in token as `Authorization: Bearer`;
// the event stream is read with fetch (EventSource cannot send that header), so the server's
// access control applies to the page exactly as to any other client.

// A call that gets no answer within this long counts as the server being unreachable (reads;
// a change may wait for the planner longer).
export const CALL_TIMEOUT_MS = 10000;
const CHANGE_TIMEOUT_MS = 30000;

export class Api {
  constructor(token) {
    this.token = token;
    // Told of every answer (true: the server answered, whatever it said) and of every call
    // that got none (false: refused, reset, timed out). The page's connection state is this.
    this.onContact = () => {};
  }

  // One call: resolves to {status, ok, data, retryAfter}; data is the parsed JSON (an error
  // body {code, field, message} when not ok); retryAfter the seconds of a 429 or 503's
  // Retry-After. Network failures and timeouts resolve with status 0.
  async call(method, path, body, extraHeaders = {}) {
    const headers = { Authorization: `Bearer ${this.token}`, ...extraHeaders };
    const limit = method === 'GET' ? CALL_TIMEOUT_MS : CHANGE_TIMEOUT_MS;
    const init = { method, headers, signal: AbortSignal.timeout(limit) };
    if (body !== undefined) {
      headers['Content-Type'] = 'application/json';
      init.body = JSON.stringify(body);
    }
    let res, text;
    try {
      res = await fetch(path, init);
      text = await res.text();
    } catch (e) {
      this.onContact(false);
      const why = e.name === 'TimeoutError' ? `no answer in ${limit / 1000} s` : e.message;
      return { status: 0, ok: false, data: { code: 'network', field: '', message: `cannot reach the server (${why})` } };
    }
    this.onContact(true);
    const retryAfter = parseFloat(res.headers.get('Retry-After'));
    let data = null;
    if (text) {
      try {
        data = JSON.parse(text);
      } catch {
        data = { code: 'not_json', field: '', message: text.slice(0, 200) };
      }
    }
    return { status: res.status, ok: res.ok, data, retryAfter: isFinite(retryAfter) ? retryAfter : null };
  }

  get(path) {
    return this.call('GET', path);
  }
  post(path, body, headers) {
    return this.call('POST', path, body, headers);
  }
  del(path) {
    return this.call('DELETE', path);
  }

  // Every snapshot, in an order that makes them one consistent starting point for the event
  // stream: the clock and the schedule first (the schedule's last_event says which events it
  // reflects), the map, robots and requests after it (so they reflect at least those).
  // {ok: true, clock, schedule, map, robots, requests} or {ok: false, why, signOut, retryAfter}:
  // signOut when the server does not know the key, retryAfter (s) when it asks to slow down.
  async snapshots() {
    const first = await Promise.all([this.get('/api/v1/clock'), this.get('/api/v1/schedule')]);
    const rest = first.every((r) => r.ok)
      ? await Promise.all([this.get('/api/v1/map'), this.get('/api/v1/robots'), this.get('/api/v1/requests')])
      : [];
    const all = [...first, ...rest];
    if (all.some((r) => r.status === 401)) return { ok: false, signOut: true, why: 'the server does not know this key' };
    const bad = all.find((r) => !r.ok);
    if (bad) {
      const why = bad.status === 0 ? bad.data.message : `the server answers ${bad.status}: ${errorText(bad)}`;
      return { ok: false, why, retryAfter: bad.status === 429 ? bad.retryAfter ?? 1 : null };
    }
    const [clock, schedule] = first;
    const [map, robots, requests] = rest;
    return { ok: true, clock: clock.data, schedule: schedule.data, map: map.data, robots: robots.data.robots, requests: requests.data.requests };
  }

  // Reads the Server-Sent Events stream, calling onEvent(EventView) for each event after
  // `after` (0: the server's whole recent backlog; the server sends what it still keeps past
  // that id, then live events). Resolves when the server ends the stream; rejects with
  // {status} when the server refuses it (status 0: it cannot be reached, or the connection
  // broke). Every chunk, keep-alive comments too, counts as contact.
  async stream(after, onEvent, signal) {
    let res;
    try {
      res = await fetch('/api/v1/events', {
        headers: { Authorization: `Bearer ${this.token}`, 'Last-Event-ID': String(after), Accept: 'text/event-stream' },
        signal,
      });
    } catch (e) {
      if (!signal.aborted) this.onContact(false);
      throw Object.assign(new Error(`event stream: ${e.message}`), { status: 0 });
    }
    this.onContact(true);
    if (!res.ok || !res.body) {
      const err = new Error(`event stream refused: HTTP ${res.status}`);
      err.status = res.status;
      throw err;
    }
    const reader = res.body.getReader();
    const dec = new TextDecoder();
    let buf = '';
    for (;;) {
      let chunk;
      try {
        chunk = await reader.read();
      } catch (e) {
        if (signal.aborted) throw e;
        throw Object.assign(new Error(`event stream broke: ${e.message}`), { status: 0 });
      }
      const { value, done } = chunk;
      if (done) return;
      this.onContact(true);
      buf += dec.decode(value, { stream: true });
      let cut;
      while ((cut = buf.search(/\r?\n\r?\n/)) >= 0) {
        const block = buf.slice(0, cut);
        buf = buf.slice(cut).replace(/^\r?\n\r?\n/, '');
        const data = [];
        for (const line of block.split(/\r?\n/)) {
          if (line.startsWith('data:')) data.push(line.slice(5).replace(/^ /, ''));
        }
        if (data.length === 0) continue; // keep-alive comment
        let ev;
        try {
          ev = JSON.parse(data.join('\n'));
        } catch {
          continue;
        }
        onEvent(ev);
      }
    }
  }
}

// Waits between tries that fail: exponential from `first` ms, doubling up to `cap`, each wait
// drawn at random from its upper half (jitter), so the pages of a fleet's operators do not all
// knock at the same moment when a server comes back.
export class Backoff {
  constructor(first = 500, cap = 5000, random = Math.random) {
    this.first = first;
    this.cap = cap;
    this.random = random;
    this.tries = 0;
  }

  // The next wait in ms.
  next() {
    const full = Math.min(this.cap, this.first * 2 ** Math.min(this.tries, 30));
    this.tries += 1;
    return full / 2 + (this.random() * full) / 2;
  }

  reset() {
    this.tries = 0;
  }
}

// Whether the server can be reached, as the page last found out. `contact(true)` for every
// answer, `contact(false)` for a call that got none; `lost` and `back` are the page's hooks.
// The page is *down* from the first call that gets no answer until `back()`, which the page
// calls once it has reloaded its state (answers meanwhile do not make it up again: the page
// shows what it has only when that is the server's state again).
export class Connection {
  constructor() {
    this.up = true;
    this.heardAt = Date.now(); // wall-clock ms of the last answer
    this.lostAt = null; // wall-clock ms of the first call that got none
    this.why = '';
    this.tries = 0; // reconnect tries since it went down
    this.nextTry = null; // wall-clock ms of the next try, while waiting for it
    this.reconnects = 0; // times it came back
    this.backAt = null; // wall-clock ms it last came back (state reloaded)
    this.onLost = () => {};
  }

  contact(ok, why = 'the server does not answer') {
    if (ok) this.heardAt = Date.now();
    else this.lost(why);
  }

  lost(why) {
    if (!this.up) return;
    this.up = false;
    this.lostAt = Date.now();
    this.why = why;
    this.tries = 0;
    this.onLost(why);
  }

  // Back: the page's state was reloaded. Returns how long it was down, in ms.
  back() {
    const down = Date.now() - (this.lostAt ?? Date.now());
    this.up = true;
    this.nextTry = null;
    this.reconnects += 1;
    this.backAt = Date.now();
    return down;
  }

  // Signed out: nothing to be connected to.
  reset() {
    this.up = true;
    this.nextTry = null;
    this.lostAt = null;
  }

  // What the tests and the banner read.
  snapshot() {
    const { up, heardAt, lostAt, why, tries, nextTry, reconnects, backAt } = this;
    return { up, heardAt, lostAt, why, tries, nextTry, reconnects, backAt };
  }
}

// The message of an error body, naming the field when there is one.
export function errorText(r) {
  const d = r.data || {};
  const msg = d.message || `HTTP ${r.status}`;
  return d.field ? `${d.field}: ${msg}` : msg;
}
