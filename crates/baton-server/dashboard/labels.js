// Map labels that never overlap: each label, most important first, goes in the first of eight
// spots around its point (above, below, right, left, then the corners; then the same further
// out) whose box meets no box
// placed before it (labels, robot discs) and lies inside the canvas; a label with no free spot
// is left out (what it names is also in the tables). The boxes drawn are kept for the tests.

const WIDTHS = new Map(); // font|text -> width in CSS pixels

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

function overlaps(a, b) {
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

// Places and draws `labels` ([{text, x, y, gap, font, colour}], most important first) on `g`,
// avoiding `taken` (boxes {x0, y0, x1, y1}, which it extends) within a w × h canvas. Returns
// the boxes drawn, each with its text.
export function drawLabels(g, labels, taken, w, h) {
  const drawn = [];
  const hgt = 12;
  g.textAlign = 'left';
  g.textBaseline = 'top';
  let font = '';
  for (const l of labels) {
    const tw = width(g, l.font, l.text) + 2;
    // A second ring further out when the first is full (a room with robots parked on it).
    const ring = [...spots(l.x, l.y, l.gap, tw, hgt), ...spots(l.x, l.y, l.gap + 12, tw, hgt)];
    for (const [x0, y0] of ring) {
      const box = { x0, y0, x1: x0 + tw, y1: y0 + hgt };
      if (x0 < 0 || y0 < 0 || box.x1 > w || box.y1 > h) continue;
      if (taken.some((t) => overlaps(t, box))) continue;
      taken.push(box);
      if (font !== l.font) g.font = font = l.font;
      g.fillStyle = 'rgba(251,251,248,0.85)';
      g.fillRect(box.x0, box.y0, tw, hgt);
      g.fillStyle = l.colour;
      g.fillText(l.text, x0 + 1, y0 + 0.5);
      drawn.push({ text: l.text, ...box });
      break;
    }
  }
  g.textBaseline = 'alphabetic';
  return drawn;
}
