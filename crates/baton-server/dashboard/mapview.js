// The map pane: two stacked canvases. The building graph is drawn on the lower one once per
// map revision and size; each frame redraws only the upper one (transparent): the planned
// routes, transfer points, waiting items and robots.

import { robotPoint } from './geometry.js';
import { robotColour } from './state.js';

const PAD = 28;

export class MapView {
  constructor(canvas, base) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.base = base;
    this.baseKey = '';
    this.selected = { pickup: null, dropoff: null, edge: null };
    this.scale = 1;
    this.sprites = new Sprites();
    // The canvas's size is kept from a ResizeObserver: reading it while drawing would force a
    // layout of the page in the middle of a frame (the rows an event changed just before).
    this.boxW = 0;
    this.boxH = 0;
    this.onResize = null;
    new ResizeObserver((entries) => {
      for (const e of entries) {
        this.boxW = Math.round(e.contentRect.width);
        this.boxH = Math.round(e.contentRect.height);
      }
      if (this.onResize) this.onResize();
    }).observe(canvas);
  }

  // Fits the canvas to its box (CSS pixels × device pixel ratio).
  resize() {
    const dpr = window.devicePixelRatio || 1;
    // Before the observer's first report (the first drawing), the size is read once.
    const w = Math.max(200, this.boxW || this.canvas.clientWidth);
    const h = Math.max(160, this.boxH || this.canvas.clientHeight);
    if (this.canvas.width !== Math.round(w * dpr) || this.canvas.height !== Math.round(h * dpr)) {
      this.canvas.width = Math.round(w * dpr);
      this.canvas.height = Math.round(h * dpr);
    }
    this.w = w;
    this.h = h;
    this.dpr = dpr;
  }

  fit(L) {
    const b = L.box;
    const sx = (this.w - 2 * PAD) / (b.maxX - b.minX || 1);
    const sy = (this.h - 2 * PAD) / (b.maxY - b.minY || 1);
    this.scale = Math.min(sx, sy);
    this.ox = PAD + ((this.w - 2 * PAD) - this.scale * (b.maxX - b.minX)) / 2 - this.scale * b.minX;
    this.oy = PAD + ((this.h - 2 * PAD) - this.scale * (b.maxY - b.minY)) / 2 + this.scale * b.maxY;
  }

  // Map coordinates to canvas pixels (y grows up on the map, down on the screen).
  px(p) {
    return [this.ox + this.scale * p.x, this.oy - this.scale * p.y];
  }

  drawBase(L, force) {
    const key = `${L.revision}|${this.w}x${this.h}|${this.dpr}|${L.nodes.length}`;
    if (!force && key === this.baseKey) return;
    this.baseKey = key;
    const c = this.base;
    if (c.width !== this.canvas.width || c.height !== this.canvas.height) {
      c.width = this.canvas.width;
      c.height = this.canvas.height;
    }
    const g = c.getContext('2d');
    g.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    g.fillStyle = '#fbfbf8';
    g.fillRect(0, 0, this.w, this.h);
    g.lineCap = L.grid ? 'butt' : 'round';
    g.strokeStyle = '#c9c9c0';
    const sw = Math.max(1, Math.min(6, this.scale * 0.25));
    g.lineWidth = sw;
    if (L.grid) {
      // A grid's streets are whole rows and columns: 62 lines instead of 1860 edges on 30×30,
      // each a rectangle (what a butt-capped straight stroke is, and much cheaper to fill).
      const { w, h, block } = L.grid;
      const [x0, y0] = this.px({ x: 0, y: h * block });
      const [x1, y1] = this.px({ x: w * block, y: 0 });
      g.fillStyle = '#c9c9c0';
      for (let y = 0; y <= h; y++) {
        const [, py] = this.px({ x: 0, y: y * block });
        g.fillRect(x0, py - sw / 2, x1 - x0, sw);
      }
      for (let x = 0; x <= w; x++) {
        const [px] = this.px({ x: x * block, y: 0 });
        g.fillRect(px - sw / 2, y0, sw, y1 - y0);
      }
      // Blocked streets: cover the line, then mark it.
      g.strokeStyle = '#fbfbf8';
      g.beginPath();
      for (const e of L.edges) {
        if (!e.blocked) continue;
        g.moveTo(...this.px(L.nodes[e.a]));
        g.lineTo(...this.px(L.nodes[e.b]));
      }
      g.stroke();
    } else {
      g.beginPath();
      for (const e of L.edges) {
        if (e.blocked) continue;
        const [x1, y1] = this.px(L.nodes[e.a]);
        const [x2, y2] = this.px(L.nodes[e.b]);
        g.moveTo(x1, y1);
        g.lineTo(x2, y2);
      }
      g.stroke();
    }
    g.strokeStyle = '#c0392b';
    g.setLineDash([4, 4]);
    g.lineWidth = 2;
    g.beginPath();
    for (const e of L.edges) {
      if (!e.blocked) continue;
      const [x1, y1] = this.px(L.nodes[e.a]);
      const [x2, y2] = this.px(L.nodes[e.b]);
      g.moveTo(x1, y1);
      g.lineTo(x2, y2);
    }
    g.stroke();
    g.setLineDash([]);
    const labels = L.kind !== 'grid' && L.nodes.length <= 80;
    const r = L.kind === 'grid' ? Math.max(0.8, Math.min(2, this.scale * 0.08)) : 2.5;
    g.fillStyle = '#8a8a80';
    if (L.kind === 'grid') {
      // Hundreds of intersections: squares are much cheaper than arcs and look the same.
      for (const n of L.nodes) {
        const [x, y] = this.px(n);
        g.fillRect(x - r, y - r, 2 * r, 2 * r);
      }
    } else {
      g.beginPath();
      for (const n of L.nodes) {
        const [x, y] = this.px(n);
        g.moveTo(x + r, y);
        g.arc(x, y, r, 0, Math.PI * 2);
      }
      g.fill();
    }
    if (labels) {
      g.font = '11px system-ui, sans-serif';
      g.fillStyle = '#444';
      g.textAlign = 'center';
      for (const n of L.nodes) {
        // Corridor junctions (cs3, cn0, cx) stay unlabelled: the rooms are what people name.
        if (/^c[a-z]?\d*$/.test(n.id)) continue;
        const [x, y] = this.px(n);
        g.fillText(n.id, x, y - 6);
      }
    }
  }

  // Redraws the whole pane from the model at server time `now`.
  draw(model, now, force = false) {
    const L = model.layout;
    this.resize();
    const g = this.ctx;
    g.setTransform(1, 0, 0, 1, 0, 0);
    if (!L) {
      g.clearRect(0, 0, this.canvas.width, this.canvas.height);
      return;
    }
    this.fit(L);
    this.drawBase(L, force);
    g.clearRect(0, 0, this.canvas.width, this.canvas.height);
    g.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    const lw = Math.max(1.5, Math.min(4, this.scale * 0.18));
    // Planned routes.
    g.lineJoin = 'round';
    g.globalAlpha = 0.55;
    model.order.forEach((id, i) => {
      const pts = model.route(id);
      if (pts.length < 2) return;
      const r = model.robots.get(id);
      const here = r ? robotPoint(L, r, now) : null;
      g.strokeStyle = robotColour(i);
      g.lineWidth = lw;
      g.beginPath();
      const [x0, y0] = here ? this.px(here) : this.px(L.nodes[pts[0]]);
      g.moveTo(x0, y0);
      for (let k = 1; k < pts.length; k++) {
        const [x, y] = this.px(L.nodes[pts[k]]);
        g.lineTo(x, y);
      }
      g.stroke();
    });
    g.globalAlpha = 1;
    // Items waiting for pickup (small squares in their robot's colour) and transfer points.
    const colourOf = new Map(model.order.map((id, i) => [id, robotColour(i)]));
    const s = Math.max(3, Math.min(6, this.scale * 0.3));
    for (const [id, p] of model.plans) {
      if (!p.alive) continue;
      const colour = colourOf.get(id) || '#333';
      let fill = null;
      for (const a of p.actions) {
        if (a.kind !== 'retrieve' && a.kind !== 'transfer_send') continue;
        const n = L.nodes[L.index.get(a.location)];
        if (!n) continue;
        const [x, y] = this.px(n);
        if (a.kind === 'retrieve') {
          if (fill !== colour) g.fillStyle = fill = colour;
          g.fillRect(x - s / 2, y - s / 2, s, s);
        } else {
          fill = null;
          g.fillStyle = '#f1c40f';
          g.strokeStyle = '#7d6608';
          g.lineWidth = 1.2;
          g.beginPath();
          g.moveTo(x, y - s - 2);
          g.lineTo(x + s + 2, y);
          g.lineTo(x, y + s + 2);
          g.lineTo(x - s - 2, y);
          g.closePath();
          g.fill();
          g.stroke();
        }
      }
    }
    // Selected pickup and dropoff.
    for (const [which, colour] of [['pickup', '#1e8449'], ['dropoff', '#884ea0']]) {
      const n = L.nodes[L.index.get(this.selected[which])];
      if (!n) continue;
      const [x, y] = this.px(n);
      g.strokeStyle = colour;
      g.lineWidth = 3;
      g.beginPath();
      g.arc(x, y, 9, 0, Math.PI * 2);
      g.stroke();
    }
    if (this.selected.edge) {
      const [a, b] = this.selected.edge;
      const p = L.nodes[L.index.get(a)], q = L.nodes[L.index.get(b)];
      if (p && q) {
        g.strokeStyle = '#e67e22';
        g.lineWidth = 5;
        g.beginPath();
        g.moveTo(...this.px(p));
        g.lineTo(...this.px(q));
        g.stroke();
      }
    }
    // Robots, with the number of items aboard.
    const rr = Math.max(5, Math.min(10, this.scale * 0.45));
    g.textAlign = 'center';
    g.textBaseline = 'middle';
    // Robots at the same spot are fanned out around it, so each stays visible.
    const spots = new Map();
    const placed = [];
    model.order.forEach((id, i) => {
      const r = model.robots.get(id);
      const pt = r && robotPoint(L, r, now);
      if (!pt) return;
      const [x, y] = this.px(pt);
      const key = `${Math.round(x / rr)},${Math.round(y / rr)}`;
      const k = spots.get(key) || 0;
      spots.set(key, k + 1);
      placed.push({ id, i, r, x, y, k, key, lx: x, ly: y + rr + 8 });
    });
    for (const p of placed) {
      const n = spots.get(p.key);
      if (n > 1) {
        const a = (2 * Math.PI * p.k) / n - Math.PI / 2;
        p.lx = p.x + Math.cos(a) * rr * 3.6;
        p.ly = p.y + Math.sin(a) * rr * 3.0;
        p.x += Math.cos(a) * rr * 1.4;
        p.y += Math.sin(a) * rr * 1.4;
      }
    }
    // Each look (colour, dead or not, items aboard) is drawn once, then copied.
    this.sprites.size(`${rr}|${this.dpr}`, this.dpr, rr + 2); // the cross's ends included
    placed.forEach(({ id, i, r, x, y, lx, ly }) => {
      const dead = r.status === 'dead';
      const held = r.held ? r.held.length : 0;
      const colour = dead ? '#999' : robotColour(i);
      this.sprites.put(g, `${colour}|${dead}|${held}`, x, y, (s, cx, cy) => robotDisc(s, cx, cy, rr, colour, dead, held));
      if (model.order.length <= 12) {
        g.fillStyle = '#222';
        g.font = '11px system-ui, sans-serif';
        g.fillText(id, lx, ly);
      }
    });
    g.textBaseline = 'alphabetic';
  }

  // The node nearest a click (CSS pixels in the canvas), within 14 px.
  nodeAt(L, cx, cy) {
    let best = null;
    let bd = 14;
    for (const n of L.nodes) {
      const [x, y] = this.px(n);
      const d = Math.hypot(x - cx, y - cy);
      if (d < bd) { bd = d; best = n.id; }
    }
    return best;
  }

  // The edge nearest a click, within 10 px: [from, to] node ids.
  edgeAt(L, cx, cy) {
    let best = null;
    let bd = 10;
    for (const e of L.edges) {
      const [x1, y1] = this.px(L.nodes[e.a]);
      const [x2, y2] = this.px(L.nodes[e.b]);
      const dx = x2 - x1, dy = y2 - y1;
      const t = Math.max(0, Math.min(1, ((cx - x1) * dx + (cy - y1) * dy) / (dx * dx + dy * dy || 1)));
      const d = Math.hypot(x1 + t * dx - cx, y1 + t * dy - cy);
      if (d < bd) { bd = d; best = [L.nodes[e.a].id, L.nodes[e.b].id]; }
    }
    return best;
  }
}

// A robot's disc in `colour` centred on (x, y): white outline, a red cross if dead, the number
// of items aboard.
function robotDisc(g, x, y, rr, colour, dead, held) {
  g.fillStyle = colour;
  g.strokeStyle = '#fff';
  g.lineWidth = 1.5;
  g.beginPath();
  g.arc(x, y, rr, 0, Math.PI * 2);
  g.fill();
  g.stroke();
  if (dead) {
    g.strokeStyle = '#c0392b';
    g.lineWidth = 2;
    g.beginPath();
    g.moveTo(x - rr, y - rr);
    g.lineTo(x + rr, y + rr);
    g.moveTo(x + rr, y - rr);
    g.lineTo(x - rr, y + rr);
    g.stroke();
  }
  if (held > 0) {
    g.font = `bold ${Math.round(rr * 1.1)}px system-ui, sans-serif`;
    g.textAlign = 'center';
    g.textBaseline = 'middle';
    g.fillStyle = '#fff';
    g.fillText(String(held), x, y + 0.5);
  }
}

// Small drawings used many times over (a robot's disc, a timeline mark): each is drawn once
// into a canvas of its own, then copied wherever it goes, to whole device pixels (at most half
// a pixel from where it would be drawn). A copy costs far less than filling and stroking the
// shape again.
export class Sprites {
  constructor() {
    this.key = '';
    this.cache = new Map();
  }

  // Sprites reach `reach` CSS pixels from their centre at device pixel ratio `dpr`; when `key`
  // (what their drawings depend on: size, ratio) changes, they are drawn again.
  size(key, dpr, reach) {
    if (key === this.key) return;
    this.key = key;
    this.cache.clear();
    this.dpr = dpr;
    this.half = Math.ceil(reach * dpr); // device pixels either side of the centre
  }

  // Copies sprite `key` onto `g` (scaled to CSS pixels by the ratio) centred on (x, y); the
  // first time, draw(g, cx, cy) draws it with its centre at (cx, cy).
  put(g, key, x, y, draw) {
    let c = this.cache.get(key);
    if (!c) {
      c = document.createElement('canvas');
      c.width = c.height = 2 * this.half;
      const s = c.getContext('2d');
      s.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
      draw(s, this.half / this.dpr, this.half / this.dpr);
      this.cache.set(key, c);
    }
    const d = this.dpr;
    g.drawImage(c, (Math.round(x * d) - this.half) / d, (Math.round(y * d) - this.half) / d, c.width / d, c.height / d);
  }
}
