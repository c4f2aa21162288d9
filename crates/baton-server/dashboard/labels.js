// Map labels that never overlap: each label, most important first, goes in the first spot
// around its point whose box meets no box placed before it (labels, robot discs) and lies
// inside the canvas. The spots are eight around the point (above, below, right, left, then the
// corners), then the same further out; a label placed in one of the two outer rings gets a
// leader line back to its point. A label with no free spot is not drawn but reported, so the
// map can name it another way (the places list and the callout, mapview.js).

const WIDTHS = new Map(); // font|text -> width in CSS pixels
const HEIGHT = 12;
// How far past a label's own gap each ring of spots lies; rings from LEADER on get a line.
const RINGS = [0, 12, 26, 42];
const LEADER = 2;

function width(g, font, text) {
  const key = `${font}|${text}`;
  let w = WIDTHS.get(key);
  if (w === undefined) {
    g.font = font;
    w = g.measureText(text).width;
    if (WIDTHS.size > 4000) WIDTHS.clear();
    WIDTHS.set(key, w);
  }
  return w;
}

export function overlaps(a, b) {
  return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
}

// The eight spots around a point at (x, y) that keeps `gap` px clear, for a w × h label.
function spots(x, y, gap, w, h) {
  const up = y - gap - h, down = y + gap, left = x - gap - w, right = x + gap;
  return [
    [x - w / 2, up], [x - w / 2, down], [right, y - h / 2], [left, y - h / 2],
    [right, up], [left, up], [right, down], [left, down],
  ];
}

// The first free box for label `l` (tw px wide) and the ring it is in, or null.
function place(l, tw, taken, w, h) {
  for (let k = 0; k < RINGS.length; k++) {
    for (const [x0, y0] of spots(l.x, l.y, l.gap + RINGS[k], tw, HEIGHT)) {
      const box = { x0, y0, x1: x0 + tw, y1: y0 + HEIGHT };
      if (x0 < 0 || y0 < 0 || box.x1 > w || box.y1 > h) continue;
      if (!taken.some((t) => overlaps(t, box))) return { box, ring: k };
    }
  }
  return null;
}

// A thin line from the label's point to the nearest point of its box.
function leader(g, l, box, colour) {
  const x = Math.max(box.x0, Math.min(l.x, box.x1));
  const y = Math.max(box.y0, Math.min(l.y, box.y1));
  g.strokeStyle = colour;
  g.lineWidth = 1;
  g.beginPath();
  g.moveTo(l.x, l.y);
  g.lineTo(x, y);
  g.stroke();
}

// Places and draws `labels` ([{text, x, y, gap, font, colour}], most important first) on `g`,
// avoiding `taken` (boxes {x0, y0, x1, y1}, which it extends) within a w × h canvas. Returns
// {drawn: the boxes drawn, each with its text, missed: the labels with no free spot}.
export function drawLabels(g, labels, taken, w, h) {
  const drawn = [];
  const missed = [];
  g.textAlign = 'left';
  g.textBaseline = 'top';
  let font = '';
  for (const l of labels) {
    const tw = width(g, l.font, l.text) + 2;
    const spot = place(l, tw, taken, w, h);
    if (!spot) {
      missed.push(l);
      continue;
    }
    const { box, ring } = spot;
    taken.push(box);
    if (ring >= LEADER) leader(g, l, box, l.colour);
    if (font !== l.font) g.font = font = l.font;
    g.fillStyle = 'rgba(251,251,248,0.85)';
    g.fillRect(box.x0, box.y0, tw, HEIGHT);
    g.fillStyle = l.colour;
    g.fillText(l.text, box.x0 + 1, box.y0 + 0.5);
    drawn.push({ text: l.text, leader: ring >= LEADER, ...box });
  }
  g.textBaseline = 'alphabetic';
  return { drawn, missed };
}

// A label drawn on top of everything for the place the pointer is over or the keyboard is on
// (a place whose label had no room, or any other): a ring round its point, its name in a box
// with a border. Returns the box.
export function drawCallout(g, text, x, y, w, h) {
  const font = 'bold 12px system-ui, sans-serif';
  const tw = width(g, font, text) + 8;
  const bh = 16;
  const x0 = Math.max(0, Math.min(w - tw, x - tw / 2));
  const y0 = y - 14 - bh >= 0 ? y - 14 - bh : Math.min(h - bh, y + 14);
  g.strokeStyle = '#1b1b1b';
  g.lineWidth = 2;
  g.beginPath();
  g.arc(x, y, 8, 0, Math.PI * 2);
  g.stroke();
  g.fillStyle = '#fff';
  g.fillRect(x0, y0, tw, bh);
  g.lineWidth = 1;
  g.strokeRect(x0 + 0.5, y0 + 0.5, tw - 1, bh - 1);
  g.font = font;
  g.textAlign = 'left';
  g.textBaseline = 'middle';
  g.fillStyle = '#1b1b1b';
  g.fillText(text, x0 + 4, y0 + bh / 2 + 0.5);
  g.textBaseline = 'alphabetic';
  return { text, x0, y0, x1: x0 + tw, y1: y0 + bh };
}
