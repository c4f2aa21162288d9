// The map pane's controls: clicks choose the pickup and dropoff (or, in edge mode, an edge
// to block or reopen); the wheel (a trackpad's pinch too) zooms about the pointer, two
// fingers pinch-zoom, dragging pans, and +, − and Fit do the same from the keyboard. The hint
// under the map says what a click does now.

import { $, page, views } from './page.js';
import { invalidate } from './frame.js';
import { matchPlace } from './form.js';

let clickTarget = 'pickup';
const drag = { on: false, moved: false, x: 0, y: 0 };
const touches = new Map(); // pointerId -> {x, y}: the pointers down on the map (a pinch: two)
let pinchGap = 0; // the distance between two pointers when the pinch last zoomed

const edgeMode = () => $('edge-mode').checked && page.role === 'operator';

// Canvas pixels of a client point.
function local(x, y) {
  const box = $('map').getBoundingClientRect();
  return [x - box.left, y - box.top];
}

function mapClick(e) {
  const L = page.model.layout;
  if (!L || drag.moved) return;
  const [x, y] = local(e.clientX, e.clientY);
  const { mapView } = views;
  if (edgeMode()) {
    const edge = mapView.edgeAt(L, x, y);
    if (!edge) return;
    [$('edge-from').value, $('edge-to').value] = edge;
    mapView.selected.edge = edge;
    showMapMode();
  } else {
    const n = mapView.nodeAt(L, x, y);
    if (!n) return;
    $(clickTarget).value = n;
    setClickTarget(clickTarget === 'pickup' ? 'dropoff' : 'pickup');
    syncSelection();
  }
  invalidate({ map: true });
}

// Dragging pans (a move of more than 4 px is a drag, not a click); two pointers pinch.
function mapPointer(e) {
  if (e.type === 'pointerdown') {
    touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
    if (touches.size === 2) pinchGap = gap();
    Object.assign(drag, { on: true, moved: false, x: e.clientX, y: e.clientY });
  } else if (e.type === 'pointermove') {
    if (touches.has(e.pointerId)) touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
    if (touches.size === 2) pinch();
    else if (drag.on) pan(e);
    else hover(e);
  } else if (e.type === 'pointerleave') {
    hover(null);
  } else if (e.type === 'pointerup' || e.type === 'pointercancel') {
    touches.delete(e.pointerId);
    drag.on = false;
    // The click that follows a drag is not a choice; the next one is.
    setTimeout(() => { drag.moved = false; }, 0);
  }
}

function pan(e) {
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  if (!drag.moved && Math.hypot(dx, dy) < 4) return;
  drag.moved = true;
  views.mapView.panBy(dx, dy);
  drag.x = e.clientX;
  drag.y = e.clientY;
  invalidate({ map: true });
}

// The place under the pointer is named on top of the map (a place whose label had no room
// shows this way too).
function hover(e) {
  const L = page.model.layout;
  const { mapView } = views;
  const id = e && L ? mapView.nodeAt(L, ...local(e.clientX, e.clientY)) : null;
  if (id === mapView.hover) return;
  mapView.hover = id;
  invalidate({ map: true });
}

// The Find field: the place typed (any case) named on the map and brought into view.
function find() {
  const L = page.model.layout;
  const { mapView } = views;
  const typed = $('map-find').value;
  const m = L && typed.trim() ? matchPlace(typed, L.index) : null;
  mapView.found = m && m.name ? m.name : null;
  if (mapView.found) {
    const [x, y] = mapView.px(L.nodes[L.index.get(mapView.found)]);
    if (x < 0 || y < 0 || x > mapView.w || y > mapView.h) mapView.centreOn(L, mapView.found);
  }
  showPlacesNote();
  invalidate({ map: true });
}

// Under the map: what Find found, or how many places the tables name have no label here.
export function showPlacesNote() {
  const { mapView } = views;
  const n = mapView.unlabelled.length;
  const typed = $('map-find').value.trim();
  let text = '';
  if (typed) {
    text = mapView.found ? `${mapView.found} is ringed on the map.` : `There is no place called “${typed}”.`;
  } else if (n) {
    text = `${n} place${n === 1 ? '' : 's'} the tables name ${n === 1 ? 'has' : 'have'} no room for a label here: point at the map, type a name in Find, or zoom in.`;
  }
  const el = $('map-find-note');
  if (el.textContent !== text) el.textContent = text;
}

function gap() {
  const [a, b] = [...touches.values()];
  return Math.hypot(a.x - b.x, a.y - b.y);
}

// Two pointers moved: zoom by how much further apart they are, about their midpoint.
function pinch() {
  const now = gap();
  if (pinchGap < 1 || Math.abs(now - pinchGap) < 2) return;
  const [a, b] = [...touches.values()];
  const [cx, cy] = local((a.x + b.x) / 2, (a.y + b.y) / 2);
  views.mapView.zoomAt(now / pinchGap, cx, cy);
  zoomed();
  pinchGap = now;
  drag.moved = true;
  invalidate({ map: true });
}

// Zooms by `f` about the pointer of event `e` (or the middle); 0 fits the map again.
function zoom(f, e) {
  const box = $('map').getBoundingClientRect();
  const cx = e ? e.clientX - box.left : box.width / 2;
  const cy = e ? e.clientY - box.top : box.height / 2;
  if (f === 0) views.mapView.resetView();
  else views.mapView.zoomAt(f, cx, cy);
  zoomed();
  invalidate({ map: true });
}

// Zoomed in, a finger drags the map; fitted, it scrolls the page.
function zoomed() {
  $('map').classList.toggle('zoomed', views.mapView.view.zoom > 1);
}

function wheel(e) {
  e.preventDefault();
  // A trackpad's pinch arrives as a wheel with ctrlKey and small steps: zoom in proportion.
  const f = e.ctrlKey ? Math.exp(-e.deltaY / 100) : e.deltaY < 0 ? 1.25 : 0.8;
  zoom(f, e);
}

export function setClickTarget(t) {
  clickTarget = t;
  showMapMode();
}

// The hint under the map says what a click does now.
export function showMapMode() {
  const el = $('mapmode');
  const b = (text) => Object.assign(document.createElement('b'), { textContent: text });
  if (edgeMode()) {
    const e = views.mapView.selected.edge;
    el.replaceChildren('Click an edge to choose it for ', b('Block'), ' or ', b('Reopen'),
      e ? `; chosen: ${e[0]} – ${e[1]} (orange).` : '.');
  } else {
    el.replaceChildren('Click the map to choose the ', b(clickTarget), '.');
  }
}

// The typed pickup and dropoff, ringed on the map.
export function syncSelection() {
  views.mapView.selected.pickup = $('pickup').value.trim();
  views.mapView.selected.dropoff = $('dropoff').value.trim();
  invalidate({ map: true });
}

// The map's node names for the fields' suggestions, and the map box's shape.
export function fillNodes() {
  const L = page.model.layout;
  if (!L) return;
  const frag = document.createDocumentFragment();
  const names = L.nodes.map((n) => n.id).sort((a, b) => a.localeCompare(b, undefined, { numeric: true }));
  for (const id of names) {
    const o = document.createElement('option');
    o.value = id;
    frag.append(o);
  }
  $('nodes').replaceChildren(frag);
  // The map box takes the map's shape, so the map fills it (up to a height; style.css).
  const b = L.box;
  const aspect = Math.max(0.5, Math.min(4, (b.maxX - b.minX) / (b.maxY - b.minY || 1)));
  document.querySelector('.mapbox').style.setProperty('--map-aspect', aspect.toFixed(3));
}

// Forgets the map's choices (sign-out).
export function clearMapChoices() {
  for (const id of ['edge-from', 'edge-to']) $(id).value = '';
  $('edge-mode').checked = false;
  Object.assign(views.mapView.selected, { pickup: null, dropoff: null, edge: null });
  $('map-find').value = '';
  views.mapView.found = null;
  views.mapView.hover = null;
  views.mapView.resetView();
  zoomed();
  clickTarget = 'pickup';
}

export function wireMap() {
  const map = $('map');
  map.addEventListener('click', mapClick);
  for (const t of ['pointerdown', 'pointermove', 'pointerup', 'pointercancel', 'pointerleave']) map.addEventListener(t, mapPointer);
  $('map-find').addEventListener('input', find);
  views.mapView.onPlaces = showPlacesNote;
  map.addEventListener('wheel', wheel, { passive: false });
  $('zoom-in').addEventListener('click', () => zoom(1.5));
  $('zoom-out').addEventListener('click', () => zoom(1 / 1.5));
  $('zoom-fit').addEventListener('click', () => zoom(0));
  for (const id of ['pickup', 'dropoff']) {
    $(id).addEventListener('focus', () => setClickTarget(id));
    $(id).addEventListener('input', syncSelection);
  }
  $('edge-mode').addEventListener('change', (e) => {
    if (!e.target.checked) views.mapView.selected.edge = null;
    showMapMode();
    invalidate({ map: true });
  });
}
