// Talking to the server. Every call carries the signed-in token as `Authorization: Bearer`;
// the event stream is read with fetch (EventSource cannot send that header), so the server's
// access control applies to the page exactly as to any other client.

export class Api {
  constructor(token) {
    this.token = token;
  }

  // One call: resolves to {status, ok, data}; data is the parsed JSON (an error body
  // {code, field, message} when not ok). Network failures resolve with status 0.
  async call(method, path, body, extraHeaders = {}) {
    const headers = { Authorization: `Bearer ${this.token}`, ...extraHeaders };
    const init = { method, headers };
    if (body !== undefined) {
      headers['Content-Type'] = 'application/json';
      init.body = JSON.stringify(body);
    }
    let res;
    try {
      res = await fetch(path, init);
    } catch (e) {
      return { status: 0, ok: false, data: { code: 'network', field: '', message: `cannot reach the server (${e.message})` } };
    }
    const text = await res.text();
    let data = null;
    if (text) {
      try {
        data = JSON.parse(text);
      } catch {
        data = { code: 'not_json', field: '', message: text.slice(0, 200) };
      }
    }
    return { status: res.status, ok: res.ok, data };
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

  // Reads the Server-Sent Events stream, calling onEvent(EventView) for each event after
  // `after` (0: the server's whole recent backlog). Resolves when the stream ends; rejects
  // with {status} when the server refuses it.
  async stream(after, onEvent, signal) {
    const res = await fetch('/api/v1/events', {
      headers: { Authorization: `Bearer ${this.token}`, 'Last-Event-ID': String(after), Accept: 'text/event-stream' },
      signal,
    });
    if (!res.ok || !res.body) {
      const err = new Error(`event stream refused: HTTP ${res.status}`);
      err.status = res.status;
      throw err;
    }
    const reader = res.body.getReader();
    const dec = new TextDecoder();
    let buf = '';
    for (;;) {
      const { value, done } = await reader.read();
      if (done) return;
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

// The message of an error body, naming the field when there is one.
export function errorText(r) {
  const d = r.data || {};
  const msg = d.message || `HTTP ${r.status}`;
  return d.field ? `${d.field}: ${msg}` : msg;
}
