// The timelines pane, after the paper's Figs. 4–5: one row per robot over server time, with
// what it did (from the event stream: filled marks) and what it plans (from the schedule:
// hollow marks), a line between the two robots of each transfer, replans as ticks above the
// row, and deaths as a red cross with the rest of the row hatched.

import { robotColour, clockText } from './state.js';
import { Sprites } from './mapview.js';

const LABEL = 72;
const ROW = 24;
const AXIS = 22;

// The canvas is only as tall as the pane's view (it sticks to the top of its scroller while a
// spacer gives the scroll height), and only the rows in view are drawn: 80 robots cost what
// 24 do, and the time axis stays in view.
export class Timeline {
  constructor(canvas, scroller, space) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.scroller = scroller;
    this.space = space;
    this.past = 600; // server seconds of the past shown
    this.scrollTop = 0;
    this.maxView = 576;
    this.onScroll = null;
    this.sprites = new Sprites();
    scroller.addEventListener('scroll', () => {
      this.scrollTop = scroller.scrollTop;
      if (this.onScroll) this.onScroll();
    });
    new ResizeObserver((entries) => {
      for (const e of entries) this.width = e.contentRect.width;
      if (this.onScroll) this.onScroll();
    }).observe(scroller);
  }

  // A mark (see mark() below) centred on (x, y), copied from its sprite.
  mark(g, kind, x, y, colour, filled) {
    this.sprites.put(g, `${kind}|${colour}|${filled}`, x, y, (s, cx, cy) => mark(s, kind, cx, cy, colour, filled));
  }

  draw(model, now) {
    const f = this.frame(model, now);
    const { g, w, h } = f;
    g.fillStyle = '#fff';
    g.fillRect(0, 0, w, h);
    this.drawRows(f, model);
    this.drawTransfers(f, model);
    this.drawPlanned(f, model);
    this.drawHappened(f, model);
    this.drawAxis(f);
  }

  // Sizes the canvas to the pane's view and works out what a drawing needs: the time range
  // (some of the past, and the plans to their ends, at most two hours ahead), where a time
  // and a row go, and which rows are in view.
  frame(model, now) {
    const ids = model.order;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(300, this.width || 600);
    const full = AXIS + ROW * Math.max(1, ids.length) + 8;
    const h = Math.min(full, this.maxView);
    if (this.space.style.height !== `${full}px`) this.space.style.height = `${full}px`;
    if (this.canvas.style.height !== `${h}px`) {
      this.canvas.style.height = `${h}px`;
      this.scroller.style.height = `${h + 2}px`;
    }
    const scroll = Math.min(this.scrollTop, full - h);
    if (this.canvas.width !== Math.round(w * dpr) || this.canvas.height !== Math.round(h * dpr)) {
      this.canvas.width = Math.round(w * dpr);
      this.canvas.height = Math.round(h * dpr);
    }
    const g = this.ctx;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    this.sprites.size(String(dpr), dpr, 10); // a triangle's tip and its mitred outline: 7.6 px
    let t1 = now + 60;
    for (const p of model.plans.values()) {
      const last = p.actions[p.actions.length - 1];
      if (last && isFinite(last.time)) t1 = Math.max(t1, last.time + 20);
    }
    t1 = Math.min(t1, now + 7200);
    const t0 = Math.max(0, now - this.past);
    const span = Math.max(1, t1 - t0);
    const X = (t) => LABEL + ((t - t0) / span) * (w - LABEL - 10);
    this.X = X;
    const firstRow = Math.max(0, Math.floor(scroll / ROW) - 1);
    const lastRow = Math.min(ids.length, firstRow + Math.ceil(h / ROW) + 2);
    return {
      g, w, h, now, t0, t1, span, X,
      Y: (i) => AXIS + ROW * i + ROW / 2 - scroll,
      rowOf: new Map(ids.map((id, i) => [id, i])),
      inView: (i) => i >= firstRow && i < lastRow,
    };
  }

  // Each row in view: its robot's name and the span of its plan.
  drawRows({ g, w, now, t0, t1, X, Y, inView }, model) {
    g.textAlign = 'left';
    model.order.forEach((id, i) => {
      if (!inView(i)) return;
      const y = Y(i);
      if (i % 2) {
        g.fillStyle = '#f7f7f4';
        g.fillRect(0, y - ROW / 2, w, ROW);
      }
      const r = model.robots.get(id);
      g.fillStyle = r && r.status === 'dead' ? '#999' : '#222';
      g.font = '11px system-ui, sans-serif';
      g.fillText(id, 4, y + 4);
      g.strokeStyle = robotColour(i);
      g.globalAlpha = 0.35;
      g.lineWidth = 2;
      g.beginPath();
      g.moveTo(X(Math.max(t0, now)), y);
      const p = model.plans.get(id);
      const last = p && p.actions.length ? p.actions[p.actions.length - 1].time : now;
      g.lineTo(X(Math.min(t1, Math.max(now, last))), y);
      g.stroke();
      g.globalAlpha = 1;
    });
  }

  // Hand-overs: planned ones dashed between the two rows, those done solid.
  drawTransfers({ g, t0, t1, X, Y, rowOf }, model) {
    g.setLineDash([3, 3]);
    g.strokeStyle = '#b7950b';
    g.lineWidth = 1.2;
    g.beginPath();
    for (const [id, p] of model.plans) {
      const i = rowOf.get(id);
      if (i === undefined || !p.alive) continue;
      for (const a of p.actions) {
        if (a.kind !== 'transfer_send') continue;
        const j = rowOf.get(a.partner);
        if (j === undefined || a.time < t0 || a.time > t1) continue;
        g.moveTo(X(a.time), Y(i));
        g.lineTo(X(a.time), Y(j));
      }
    }
    g.stroke();
    g.setLineDash([]);
    g.strokeStyle = '#7d6608';
    g.lineWidth = 1.6;
    g.beginPath();
    for (const x of model.transfers) {
      const i = rowOf.get(x.from), j = rowOf.get(x.to);
      if (i === undefined || j === undefined || x.t < t0) continue;
      g.moveTo(X(x.t), Y(i));
      g.lineTo(X(x.t), Y(j));
    }
    g.stroke();
  }

  // Planned actions: hollow marks.
  drawPlanned({ g, t0, t1, X, Y, rowOf, inView }, model) {
    g.lineWidth = 1.5;
    for (const [id, p] of model.plans) {
      const i = rowOf.get(id);
      if (i === undefined || !p.alive || !inView(i)) continue;
      const colour = robotColour(i);
      for (const a of p.actions) {
        if (a.kind === 'start' || a.kind === 'end' || a.time < t0 || a.time > t1) continue;
        this.mark(g, a.kind, X(a.time), Y(i), colour, false);
      }
    }
  }

  // What happened: filled marks, replans, deaths (shaded until the robot came back), returns,
  // delays.
  drawHappened(f, model) {
    const { g, t0, X, Y, rowOf, inView } = f;
    for (const [id, list] of model.marks) {
      const i = rowOf.get(id);
      if (i === undefined || !inView(i)) continue;
      const y = Y(i);
      const colour = robotColour(i);
      g.fillStyle = colour;
      g.strokeStyle = colour;
      for (const m of list) {
        if (m.t < t0) continue;
        this.happened(f, m, list, X(m.t), y, colour);
      }
    }
  }

  // One thing that happened, at (x, y) on a row in `colour`.
  happened({ g, t1, now, X }, m, list, x, y, colour) {
    switch (m.kind) {
      case 'retrieve':
      case 'deliver':
      case 'send':
      case 'receive':
      case 'return':
        this.mark(g, m.kind, x, y, colour, true);
        break;
      case 'replan':
        g.fillStyle = '#555';
        g.fillRect(x - 0.5, y - ROW / 2 + 1, 1, 5);
        g.fillStyle = colour;
        break;
      case 'dead':
        g.strokeStyle = '#c0392b';
        g.lineWidth = 2.5;
        g.beginPath();
        g.moveTo(x - 6, y - 6); g.lineTo(x + 6, y + 6);
        g.moveTo(x + 6, y - 6); g.lineTo(x - 6, y + 6);
        g.stroke();
        g.fillStyle = 'rgba(192,57,43,0.10)';
        g.fillRect(x, y - ROW / 2, X(Math.min(t1, backAfter(list, m.t, now))) - x, ROW);
        g.fillStyle = colour;
        g.strokeStyle = colour;
        g.lineWidth = 1.5;
        break;
      case 'back':
        g.fillStyle = '#1e8449';
        g.fillRect(x - 1, y - ROW / 2 + 2, 2, ROW - 4);
        g.fillStyle = colour;
        break;
      case 'delayed':
        g.fillStyle = '#e67e22';
        g.fillRect(x - 3, y + ROW / 2 - 5, 6, 3);
        g.fillStyle = colour;
        break;
      default:
        break;
    }
  }

  // The time axis, a tick every "nice" step, and the blue line at now.
  drawAxis({ g, w, h, now, t0, t1, span, X }) {
    const step = nice(span / Math.max(2, (w - LABEL) / 90));
    g.fillStyle = '#fff';
    g.fillRect(0, 0, w, AXIS - 4);
    g.strokeStyle = '#e4e4e4';
    g.fillStyle = '#666';
    g.font = '10px system-ui, sans-serif';
    g.textAlign = 'center';
    g.lineWidth = 1;
    g.beginPath();
    for (let t = Math.ceil(t0 / step) * step; t <= t1; t += step) {
      const x = X(t);
      g.moveTo(x, AXIS - 6);
      g.lineTo(x, AXIS - 2);
      g.fillText(clockText(t), x, 12);
    }
    g.stroke();
    g.strokeStyle = '#2471a3';
    g.lineWidth = 1.5;
    g.beginPath();
    g.moveTo(X(now), AXIS - 6);
    g.lineTo(X(now), h);
    g.stroke();
  }
}

function backAfter(list, t, now) {
  for (const m of list) if (m.kind === 'back' && m.t >= t) return m.t;
  return now;
}

// A retrieve is a triangle up, a deliver a triangle down, a transfer half a circle (send) or a
// ring (receive), a return a square; filled (done) or white with an outline (planned).
function mark(g, kind, x, y, colour, filled) {
  g.beginPath();
  switch (kind) {
    case 'retrieve':
      g.moveTo(x, y - 6); g.lineTo(x + 5, y + 3); g.lineTo(x - 5, y + 3); g.closePath();
      break;
    case 'deliver':
      g.moveTo(x, y + 6); g.lineTo(x + 5, y - 3); g.lineTo(x - 5, y - 3); g.closePath();
      break;
    case 'send':
    case 'transfer_send':
    case 'receive':
    case 'transfer_receive':
      g.arc(x, y, 4.5, 0, Math.PI * 2);
      break;
    default:
      g.rect(x - 4, y - 4, 8, 8);
  }
  if (filled) {
    g.fillStyle = colour;
    g.fill();
  } else {
    g.fillStyle = '#fff';
    g.strokeStyle = colour;
    g.lineWidth = 1.5;
    g.fill();
    g.stroke();
  }
}

function nice(x) {
  const steps = [1, 2, 5, 10, 15, 30, 60, 120, 300, 600, 900, 1800, 3600, 7200];
  for (const s of steps) if (s >= x) return s;
  return 7200;
}
