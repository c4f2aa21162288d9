// What the page's modules share: the signed-in session (its Api, role and who it is), the
// model of the fleet, and the views drawing it. app.js fills `views` at start-up; session.js
// sets the session at sign-in and clears it at sign-out.

import { Model } from './state.js';

export const $ = (id) => document.getElementById(id);

export const page = {
  api: null, // the signed-in Api, or null
  role: 'person', // 'person' or 'operator'
  me: null, // {role, id} of the signed-in key
  model: new Model(),
  paused: false, // the benchmark pauses network refreshes to measure drawing alone
};

// mapView, timeline, requestsTable, robotsTable, eventLog, answer, alerts, detail, operator.
export const views = {};

// Who a request's `by` names when the signed-in user made it (the operator's requests are
// made as `operator`; GET /me gives a person's id).
export function myName() {
  const me = page.me;
  if (!me) return null;
  return me.role === 'operator' ? 'operator' : me.id;
}

// Whether the signed-in user made request `q` (recorded by the server with the request).
export function isMine(q) {
  const name = myName();
  return name !== null && q != null && q.by === name;
}
