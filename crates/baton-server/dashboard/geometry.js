// The building graph as drawn: node coordinates, edges, shortest paths for planned routes,
// and where a robot is along the edge it drives.

// Builds the drawing layout of GET /api/v1/map's answer.
//   {kind, nodes: [{id, x, y}], index: Map(id -> i), edges: [{a, b, len, blocked}], adj, box}
export function layout(view) {
  const m = view.map || {};
  const nodes = [];
  const edges = [];
  if (m.kind === 'grid') {
    const w = m.width | 0;
    const h = m.height | 0;
    const blk = m.block || 1;
    for (let y = 0; y <= h; y++) {
      for (let x = 0; x <= w; x++) nodes.push({ id: `${x},${y}`, x: x * blk, y: y * blk });
    }
    const at = (x, y) => y * (w + 1) + x;
    for (let y = 0; y <= h; y++) {
      for (let x = 0; x <= w; x++) {
        if (x < w) edges.push({ a: at(x, y), b: at(x + 1, y), len: blk, directed: false, blocked: false });
        if (y < h) edges.push({ a: at(x, y), b: at(x, y + 1), len: blk, directed: false, blocked: false });
      }
    }
  } else {
    for (const n of m.nodes || []) nodes.push({ id: String(n.id), x: +n.x || 0, y: +n.y || 0 });
  }
  const index = new Map(nodes.map((n, i) => [n.id, i]));
  if (m.kind === 'graph') {
    for (const e of m.edges || []) {
      const a = index.get(e.from);
      const b = index.get(e.to);
      if (a !== undefined && b !== undefined) edges.push({ a, b, len: +e.length || 1, directed: !!e.directed, blocked: false });
    }
  }
  // Blocked edges and the edges of closed doors are left out of the map robots drive; draw
  // them, marked.
  const blocked = new Set();
  const doors = (view.doors || []).map((d) => ({ name: String(d.name), closed: !!d.closed, edges: d.edges || [] }));
  const shut = doors.filter((d) => d.closed).flatMap((d) => d.edges);
  for (const e of [...(view.blocked || []), ...shut]) {
    const a = index.get(e.from);
    const b = index.get(e.to);
    if (a === undefined || b === undefined) continue;
    blocked.add(edgeKey(a, b));
    const present = edges.find((x) => edgeKey(x.a, x.b) === edgeKey(a, b));
    if (present) present.blocked = true;
    else edges.push({ a, b, len: dist(nodes[a], nodes[b]), directed: false, blocked: true });
  }
  const adj = nodes.map(() => []);
  for (const e of edges) {
    if (e.blocked) continue;
    adj[e.a].push([e.b, e.len]);
    if (!e.directed) adj[e.b].push([e.a, e.len]);
  }
  let minX = Infinity, minY = Infinity, maxX = -Infinity, maxY = -Infinity;
  for (const n of nodes) {
    minX = Math.min(minX, n.x); maxX = Math.max(maxX, n.x);
    minY = Math.min(minY, n.y); maxY = Math.max(maxY, n.y);
  }
  if (!nodes.length) { minX = minY = 0; maxX = maxY = 1; }
  const grid = m.kind === 'grid' ? { w: m.width | 0, h: m.height | 0, block: m.block || 1 } : null;
  return {
    kind: m.kind || 'graph', grid, nodes, index, edges, adj, blocked, revision: view.revision || 0,
    blockedNames: (view.blocked || []).map((e) => ({ from: String(e.from), to: String(e.to) })),
    doors,
    box: { minX, minY, maxX: Math.max(maxX, minX + 1e-9), maxY: Math.max(maxY, minY + 1e-9) },
    paths: new Map(),
  };
}

export function edgeKey(a, b) {
  return a < b ? `${a}-${b}` : `${b}-${a}`;
}

function dist(p, q) {
  return Math.hypot(p.x - q.x, p.y - q.y);
}

// Node indices from a to b along the map: Manhattan "L" on a grid, the straight line on a
// Euclidean map, Dijkstra on a graph (one tree per source, cached until the map changes).
export function path(L, a, b) {
  if (a === b) return [a];
  if (L.kind !== 'graph') {
    if (L.kind !== 'grid') return [a, b];
    const p = L.nodes[a], q = L.nodes[b];
    const corner = L.index.get(`${Math.round(q.x / blockOf(L))},${Math.round(p.y / blockOf(L))}`);
    return corner === undefined || corner === a || corner === b ? [a, b] : [a, corner, b];
  }
  let prev = L.paths.get(a);
  if (!prev) {
    prev = dijkstra(L, a);
    if (L.paths.size > 400) L.paths.clear();
    L.paths.set(a, prev);
  }
  const out = [b];
  let v = b;
  let guard = L.nodes.length;
  while (v !== a && guard-- > 0) {
    v = prev[v];
    if (v < 0) return [a, b]; // unreachable now: draw the straight line
    out.push(v);
  }
  return out.reverse();
}

function blockOf(L) {
  // Grid nodes are spaced one block apart; the first edge has the block length.
  return L.edges.length ? L.edges[0].len : 1;
}

function dijkstra(L, s) {
  const n = L.nodes.length;
  const d = new Float64Array(n).fill(Infinity);
  const prev = new Int32Array(n).fill(-1);
  d[s] = 0;
  // Binary heap of [dist, node].
  const heap = [[0, s]];
  const push = (x) => {
    heap.push(x);
    let i = heap.length - 1;
    while (i > 0) {
      const p = (i - 1) >> 1;
      if (heap[p][0] <= heap[i][0]) break;
      [heap[p], heap[i]] = [heap[i], heap[p]];
      i = p;
    }
  };
  const pop = () => {
    const top = heap[0];
    const last = heap.pop();
    if (heap.length) {
      heap[0] = last;
      let i = 0;
      for (;;) {
        const l = 2 * i + 1, r = l + 1;
        let m = i;
        if (l < heap.length && heap[l][0] < heap[m][0]) m = l;
        if (r < heap.length && heap[r][0] < heap[m][0]) m = r;
        if (m === i) break;
        [heap[m], heap[i]] = [heap[i], heap[m]];
        i = m;
      }
    }
    return top;
  };
  while (heap.length) {
    const [du, u] = pop();
    if (du > d[u]) continue;
    for (const [v, w] of L.adj[u]) {
      if (du + w < d[v]) {
        d[v] = du + w;
        prev[v] = u;
        push([d[v], v]);
      }
    }
  }
  return prev;
}

// Where robot `r` (a RobotView) is at server time `now`, in map coordinates: on the edge it
// drives, by the time it left and the time it arrives, else at its node.
export function robotPoint(L, r, now) {
  const to = L.nodes[L.index.get(r.node)];
  if (!to) return null;
  if (!r.moving || r.from === undefined) return { x: to.x, y: to.y };
  const from = L.nodes[L.index.get(r.from)];
  if (!from) return { x: to.x, y: to.y };
  const span = (r.arrival ?? now) - (r.departed ?? now);
  const f = span > 0 ? Math.min(1, Math.max(0, (now - r.departed) / span)) : 1;
  return { x: from.x + (to.x - from.x) * f, y: from.y + (to.y - from.y) * f };
}
