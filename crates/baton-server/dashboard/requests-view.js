// The requests list and the request detail as the signed-in user follows them: their own
// requests (the server records who made each) listed first, each change of one of them said
// in the answer line, the open detail and the polite live region; cancelling from a row, with
// a confirmation and the result in the row; a row opening its detail.

import { $, page, views, isMine } from './page.js';
import { statusText } from './state.js';
import { errorText } from './api.js';
import { reloadRequest } from './refresh.js';

const told = new Map(); // request id -> the status last announced (the user's own requests)

// One request's row, the answer line, the detail and the announcement, from its view `q`.
export function showRequest(q, now) {
  views.requestsTable.update(q, now);
  views.answer.update(q, now);
  if (views.detail.id === q.id) views.detail.render(q, now);
  announce(q);
}

// Remembers what request `q` (just made) says now, so only later changes are announced.
export function knowStatus(q) {
  told.set(q.id, statusText(q));
}

// Forgets what was announced (sign-out).
export function forgetAnnounced() {
  told.clear();
}

// Tells a screen reader (the polite live region) when one of the user's own requests changes
// status.
function announce(q) {
  if (!isMine(q)) return;
  const text = statusText(q);
  const before = told.get(q.id);
  told.set(q.id, text);
  if (before === undefined || before === text) return;
  $('announce').textContent = `Request ${q.id} (${q.pickup} to ${q.dropoff}): ${text}.`;
}

// After the requests changed in bulk (a refresh), and each second (planned times say "in
// 3 min"): the user's own requests followed, and the open detail.
export function followMine(now) {
  const { detail, answer } = views;
  for (const q of page.model.requests.values()) {
    if (!isMine(q)) continue;
    answer.update(q, now);
    if (detail.id === q.id) detail.render(q, now);
    announce(q);
  }
  const q = detail.id && page.model.requests.get(detail.id);
  if (q && !isMine(q)) detail.render(q, now);
}

// A row's button (or the row itself) was used.
export async function requestAction(act, id) {
  if (act === 'details') return openDetail(id);
  if (act === 'cancel') return cancel(id);
  return undefined;
}

// Cancels request `id` once the user confirms; the result shows in its row.
async function cancel(id) {
  const { model } = page;
  const table = views.requestsTable;
  const q = model.requests.get(id);
  const what = q ? `${q.pickup} → ${q.dropoff}, ${statusText(q)}` : id;
  const aboard = q && q.status === 'picked_up';
  if (!window.confirm(`Cancel request ${id} (${what})? ${aboard ? 'It is aboard: the robot takes it back to its pickup.' : 'No robot will fetch it.'}`)) return;
  const r = await page.api.del(`/api/v1/requests/${encodeURIComponent(id)}`);
  if (r.ok) {
    table.notes.set(id, { cls: 'ok', text: 'cancelled' });
    model.setRequests([r.data]);
    showRequest(r.data, model.now());
  } else {
    table.notes.set(id, { cls: 'error', text: `not cancelled: ${errorText(r)}` });
    table.update(model.requests.get(id) || { id, status: '?' }, model.now());
    // Refused because it is settled (dropped, delivered…): the row shows what it is now.
    if (r.status !== 0) reloadRequest(id);
  }
}

// Opens the detail of request `id`, its row marked as the one shown.
export function openDetail(id) {
  const q = page.model.requests.get(id);
  if (!q) return;
  const table = views.requestsTable;
  const was = table.selected;
  table.selected = id;
  if (was) table.virt.refresh(was);
  table.virt.refresh(id);
  views.detail.open(id, q, page.model.now());
}

// The detail was closed: its row no longer marked.
export function detailClosed(id) {
  views.requestsTable.selected = null;
  views.requestsTable.virt.refresh(id);
}
