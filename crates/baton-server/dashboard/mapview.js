// The map pane: two stacked canvases. The building graph is drawn on the lower one once per
// map revision and size; each frame redraws only the upper one (transparent): the planned
// routes, transfer points, waiting items and robots.

import { robotPoint } from './geometry.js';
import { robotColour } from './state.js';
import { drawLabels, drawCallout } from './labels.js';

const PAD = 28;
const FONT = '11px system-ui, sans-serif';
const SMALL = '10px system-ui, sans-serif';
// Corridor junctions (cs3, cn0, cx): labelled after the rooms, smaller and lighter.
const CORRIDOR = /^c[a-z]?\d*$/;

export class MapView {
  // `places` is the list (visually hidden) that names the places the tables mention but the
  // map could not label.
  constructor(canvas, base, places) {
    this.canvas = canvas;
    this.places = places;
    this.placeItems = new Map(); // node id -> its <li> in `places`
    this.placesKey = '';
    this.unlabelled = []; // the places the tables mention that the last frame did not label
    this.hover = null; // the node under the pointer (its name is drawn on top)
    this.found = null; // the node typed in the map's Find field
    this.calloutBox = null; // the box of the name drawn on top in the last frame
    this.onChange = null;
    this.ctx = canvas.getContext('2d');
    this.base = base;
    this.baseKey = '';
    this.selected = { pickup: null, dropoff: null, edge: null };
    this.scale = 1;
    this.view = { zoom: 1, panX: 0, panY: 0 }; // zoom and pan on top of the fit to the box
    this.labelBoxes = []; // the labels drawn in the last frame (tests check they never overlap)
    this.routeStarts = new Map(); // robot -> the first two points of its route as last drawn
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
    const scale = Math.min(sx, sy);
    const ox = PAD + ((this.w - 2 * PAD) - scale * (b.maxX - b.minX)) / 2 - scale * b.minX;
    const oy = PAD + ((this.h - 2 * PAD) - scale * (b.maxY - b.minY)) / 2 + scale * b.maxY;
    const { zoom, panX, panY } = this.view;
    this.scale = scale * zoom;
    this.ox = ox * zoom + panX;
    this.oy = oy * zoom + panY;
  }

  // Zooms by `f` about the canvas point (cx, cy), which stays where it is; from 1× (the whole
  // map fits) to 8×.
  zoomAt(f, cx, cy) {
    const v = this.view;
    const z = Math.min(8, Math.max(1, v.zoom * f));
    if (z === 1) {
      this.view = { zoom: 1, panX: 0, panY: 0 };
      return;
    }
    v.panX = cx - (z / v.zoom) * (cx - v.panX);
    v.panY = cy - (z / v.zoom) * (cy - v.panY);
    v.zoom = z;
  }

  panBy(dx, dy) {
    if (this.view.zoom === 1) return;
    this.view.panX += dx;
    this.view.panY += dy;
  }

  resetView() {
    this.view = { zoom: 1, panX: 0, panY: 0 };
  }

  // Map coordinates to canvas pixels (y grows up on the map, down on the screen).
  px(p) {
    return [this.ox + this.scale * p.x, this.oy - this.scale * p.y];
  }

  // The lower canvas: streets or edges, blocked edges (dashed red), nodes. Drawn again only
  // when the map, the size or the view changed.
  drawBase(L, force) {
    const { zoom, panX, panY } = this.view;
    const key = `${L.revision}|${this.w}x${this.h}|${this.dpr}|${L.nodes.length}|${zoom}|${panX}|${panY}`;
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
    if (L.grid) this.drawStreets(g, L, sw);
    else this.strokeEdges(g, L, false);
    g.strokeStyle = '#c0392b';
    g.setLineDash([4, 4]);
    g.lineWidth = 2;
    this.strokeEdges(g, L, true);
    g.setLineDash([]);
    this.drawNodes(g, L);
  }

  // A grid's streets are whole rows and columns: 62 lines instead of 1860 edges on 30×30,
  // each a rectangle (what a butt-capped straight stroke is, and much cheaper to fill);
  // blocked streets are covered, to be marked after.
  drawStreets(g, L, sw) {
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
    g.strokeStyle = '#fbfbf8';
    this.strokeEdges(g, L, true);
  }

  // One path of the edges that are blocked (or not), stroked as `g` is set.
  strokeEdges(g, L, blocked) {
    g.beginPath();
    for (const e of L.edges) {
      if (Boolean(e.blocked) !== blocked) continue;
      const [x1, y1] = this.px(L.nodes[e.a]);
      const [x2, y2] = this.px(L.nodes[e.b]);
      g.moveTo(x1, y1);
      g.lineTo(x2, y2);
    }
    g.stroke();
  }

  drawNodes(g, L) {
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
    this.drawRoutes(g, model, L, now);
    this.drawWaiting(g, model, L);
    this.drawChoices(g, L);
    this.drawSelectedEdge(g, L);
    const rr = Math.max(5, Math.min(10, this.scale * 0.45));
    const placed = this.placeRobots(model, L, now, rr);
    this.drawRobots(g, placed, rr);
    this.labelBoxes = this.drawAllLabels(g, model, L, placed, rr);
    this.calloutBox = this.drawFocus(g, L);
  }

  // Each robot's planned route in its colour, from where the robot is: along the edge it
  // drives to its node, then on.
  drawRoutes(g, model, L, now) {
    const lw = Math.max(1.5, Math.min(4, this.scale * 0.18));
    this.routeStarts.clear();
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
      this.routeStarts.set(id, [[x0, y0], this.px(L.nodes[pts[here ? 0 : 1]])]);
      for (let k = here ? 0 : 1; k < pts.length; k++) {
        const [x, y] = this.px(L.nodes[pts[k]]);
        g.lineTo(x, y);
      }
      g.stroke();
    });
    g.globalAlpha = 1;
  }

  // Items waiting for pickup (small squares in their robot's colour) and planned hand-over
  // points (yellow diamonds).
  drawWaiting(g, model, L) {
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
          diamond(g, x, y, s + 2);
        }
      }
    }
  }

  // The chosen pickup (green ring) and dropoff (purple ring).
  drawChoices(g, L) {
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
  }

  // Where each robot is drawn: at its live position, robots at the same spot fanned out
  // around it so each stays visible.
  placeRobots(model, L, now, rr) {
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
      placed.push({ id, i, r, x, y, k, key });
    });
    for (const p of placed) {
      const n = spots.get(p.key);
      if (n > 1) {
        const a = (2 * Math.PI * p.k) / n - Math.PI / 2;
        p.x += Math.cos(a) * rr * 1.4;
        p.y += Math.sin(a) * rr * 1.4;
      }
    }
    return placed;
  }

  // The robots, with the number of items aboard; each look (colour, dead or not, items
  // aboard) is drawn once, then copied.
  drawRobots(g, placed, rr) {
    g.textAlign = 'center';
    g.textBaseline = 'middle';
    this.sprites.size(`${rr}|${this.dpr}`, this.dpr, rr + 2); // the cross's ends included
    placed.forEach(({ i, r, x, y }) => {
      const dead = r.status === 'dead';
      const held = r.held ? r.held.length : 0;
      const colour = dead ? '#999' : robotColour(i);
      this.sprites.put(g, `${colour}|${dead}|${held}`, x, y, (s, cx, cy) => robotDisc(s, cx, cy, rr, colour, dead, held));
    });
    g.textBaseline = 'alphabetic';
  }

  // The name of the place the pointer is over, or the one found, on top of everything.
  drawFocus(g, L) {
    const id = this.hover || this.found;
    const n = id && L.nodes[L.index.get(id)];
    if (!n) return null;
    const [x, y] = this.px(n);
    if (x < 0 || y < 0 || x > this.w || y > this.h) return null;
    return drawCallout(g, n.id, x, y, this.w, this.h);
  }

  // Centres the view on node `id` (zoomed in at least 2×), for the map's Find field.
  centreOn(L, id) {
    const n = L.nodes[L.index.get(id)];
    if (!n) return;
    if (this.view.zoom < 2) this.zoomAt(2 / this.view.zoom, this.w / 2, this.h / 2);
    this.fit(L);
    const [x, y] = this.px(n);
    this.panBy(this.w / 2 - x, this.h / 2 - y);
  }

  // The labels: robots' names first, then the places the tables name (where robots are and
  // go, the requests' pickups and dropoffs), then the other rooms, then corridor junctions;
  // none over another or over a robot (labels.js). Grids name their nodes by coordinates and
  // have none.
  drawAllLabels(g, model, L, placed, rr) {
    const named = mentioned(model);
    if (L.kind === 'grid' || L.nodes.length > 80) {
      this.listUnlabelled([...named].filter((id) => L.index.has(id)));
      return [];
    }
    const taken = placed.map((p) => ({ x0: p.x - rr, y0: p.y - rr, x1: p.x + rr, y1: p.y + rr }));
    const labels = [];
    if (model.order.length <= 12) {
      for (const p of placed) labels.push({ text: p.id, x: p.x, y: p.y, gap: rr + 1, font: FONT, colour: '#1b1b1b' });
    }
    const rank = (id) => (named.has(id) ? 0 : CORRIDOR.test(id) ? 2 : 1);
    const nodes = L.nodes.slice().sort((a, b) => rank(a.id) - rank(b.id));
    for (const n of nodes) {
      const [x, y] = this.px(n);
      const corridor = CORRIDOR.test(n.id);
      labels.push({ text: n.id, x, y, gap: 3, font: corridor ? SMALL : FONT, colour: corridor ? '#595954' : '#333', node: true });
    }
    const { drawn, missed } = drawLabels(g, labels, taken, this.w, this.h);
    this.listUnlabelled(missed.filter((l) => l.node && named.has(l.text)).map((l) => l.text));
    return drawn;
  }

  // Names the places in `ids` (mentioned by a table, not labelled in this frame) in the
  // places list, so none vanishes without a word: a screen reader reads them there, the Find
  // field and the pointer show them on the map. Written only where it changed.
  listUnlabelled(ids) {
    this.unlabelled = ids;
    if (!this.places) return;
    const key = ids.join('\n');
    if (key === this.placesKey) return;
    this.placesKey = key;
    const want = new Set(ids);
    for (const [id, li] of this.placeItems) {
      if (!want.has(id)) {
        li.remove();
        this.placeItems.delete(id);
      }
    }
    for (const id of ids) {
      if (this.placeItems.has(id)) continue;
      const li = document.createElement('li');
      li.textContent = id;
      this.places.append(li);
      this.placeItems.set(id, li);
    }
    if (this.onPlaces) this.onPlaces(ids.length);
  }

  // The edge chosen for blocking or reopening: a wide orange band under it, and, when it is
  // blocked, its red dashes again on top (the band must not hide what the edge is now).
  drawSelectedEdge(g, L) {
    if (!this.selected.edge) return;
    const [a, b] = this.selected.edge;
    const i = L.index.get(a), j = L.index.get(b);
    if (i === undefined || j === undefined) return;
    const line = () => {
      g.beginPath();
      g.moveTo(...this.px(L.nodes[i]));
      g.lineTo(...this.px(L.nodes[j]));
      g.stroke();
    };
    g.strokeStyle = 'rgba(230,126,34,0.45)';
    g.lineWidth = 9;
    g.lineCap = 'round';
    line();
    g.lineCap = 'butt';
    if (L.blocked.has(i < j ? `${i}-${j}` : `${j}-${i}`)) {
      g.strokeStyle = '#c0392b';
      g.setLineDash([4, 4]);
      g.lineWidth = 2;
      line();
      g.setLineDash([]);
    }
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

// The node names the page's tables show: where robots are and drive from, where their plans
// go, and the pickups and dropoffs of requests.
function mentioned(model) {
  const out = new Set();
  for (const r of model.robots.values()) {
    out.add(r.node);
    if (r.from) out.add(r.from);
  }
  for (const p of model.plans.values()) for (const a of p.actions) if (a.location) out.add(a.location);
  for (const q of model.requests.values()) {
    out.add(q.pickup);
    out.add(q.dropoff);
  }
  return out;
}

// A planned hand-over point: a yellow diamond reaching `s` px from (x, y).
function diamond(g, x, y, s) {
  g.fillStyle = '#f1c40f';
  g.strokeStyle = '#7d6608';
  g.lineWidth = 1.2;
  g.beginPath();
  g.moveTo(x, y - s);
  g.lineTo(x + s, y);
  g.lineTo(x, y + s);
  g.lineTo(x - s, y);
  g.closePath();
  g.fill();
  g.stroke();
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
