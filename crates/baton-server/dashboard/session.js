// Signing in and out. The key is kept in the tab's sessionStorage (never localStorage or a
// cookie) and sent on every call; GET /me says whose it is, only to decide which controls to
// show (the server checks every call). Signing out forgets the key and clears everything the
// user typed or was told, so the next person on the tab sees none of it.

import { $, page, views } from './page.js';
import { Api, errorText } from './api.js';
import { Model } from './state.js';
import { clearForm } from './form.js';
import { conn, listen, clearBanner } from './connection.js';
import { forgetAnnounced } from './requests-view.js';
import { clearMapChoices, showMapMode } from './map-input.js';

const KEY = 'baton.session';
let abort = null; // ends the signed-in session's stream and refreshes

export async function signIn(token) {
  const probe = new Api(token);
  const who = await probe.get('/api/v1/stats');
  if (who.status === 401) return 'the server does not know this key or token';
  if (!who.ok) return errorText(who);
  const m = await probe.get('/api/v1/me');
  if (!m.ok) return errorText(m);
  sessionStorage.setItem(KEY, JSON.stringify({ token, role: m.data.role, id: m.data.id }));
  start();
  // Focus to the main content, so the keyboard and a screen reader start there.
  $('app').focus();
  return null;
}

// Signed out: the key forgotten, and everything the user typed or was told cleared.
export function signOut(why) {
  sessionStorage.removeItem(KEY);
  if (abort) abort.abort();
  page.api = null;
  page.me = null;
  conn.reset();
  page.model.freeze(null);
  clearForm();
  views.answer.clear();
  views.detail.close();
  views.alerts.clear();
  forgetAnnounced();
  const { requestsTable, robotsTable } = views;
  requestsTable.notes.clear();
  robotsTable.notes.clear();
  requestsTable.onlyMine = false;
  clearMapChoices();
  for (const id of ['only-mine', 'hide-revisions']) $(id).checked = false;
  views.eventLog.hideRevisions = false;
  for (const id of ['op-answer', 'announce']) $(id).textContent = '';
  clearBanner();
  $('app').hidden = true;
  $('signin').hidden = false;
  $('signout').hidden = true;
  $('who').textContent = '';
  $('conn').textContent = 'not connected';
  $('signin-error').textContent = why || '';
  document.body.classList.remove('operator');
  $('token').focus();
}

// Starts the session kept in this tab (after sign-in, or a reload of the page).
export function start() {
  const s = JSON.parse(sessionStorage.getItem(KEY) || 'null');
  if (!s) return signOut();
  page.api = new Api(s.token);
  page.api.onContact = (ok) => conn.contact(ok);
  page.role = s.role;
  page.me = { role: s.role, id: s.id };
  page.model = new Model();
  window.baton.model = page.model;
  const operator = s.role === 'operator';
  document.body.classList.toggle('operator', operator);
  views.robotsTable.operator = operator;
  // The operator sees everyone's requests: theirs are marked and listed first. A person sees
  // only their own.
  views.requestsTable.markMine = operator;
  $('who').textContent = operator ? 'signed in as the operator' : `signed in as ${s.role} ${s.id}`;
  $('signin').hidden = true;
  $('app').hidden = false;
  $('signout').hidden = false;
  $('conn').textContent = 'connecting…';
  showMapMode();
  abort = new AbortController();
  listen(page.api, abort.signal);
  return null;
}

// Whether a session is kept in this tab.
export const hasSession = () => sessionStorage.getItem(KEY) !== null;
