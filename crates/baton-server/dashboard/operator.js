// The operator's actions: on robots (mark dead, pause, resume, decommission and its undo,
// recommission), each confirmed first when it destroys work, its result shown in the robot's
// row; on edges (block, reopen), with the list of blocked edges and a reopen button each; and
// on a building's doors, each listed with a Close or Open button.

import { errorText } from './api.js';
import { esc } from './lists.js';

const $ = (id) => document.getElementById(id);

// What each robot action asks before it is sent (null: nothing to confirm), and what it says
// once done.
const ROBOT_ACTS = {
  dead: { ask: (id) => `Mark ${id} dead? Items aboard are lost; its other work is re-planned.`, done: 'marked dead' },
  decommission: { ask: (id) => `Decommission ${id}? It delivers what it holds and takes no new work (you can recommission it after).`, done: 'decommissioned' },
  recommission: { ask: null, done: 'back in service' },
  pause: {
    ask: (id) => `Pause ${id}? It stops once it reaches the next node or finishes what it is doing, and begins nothing new until resumed. ` +
      'The planner is not told: if it stays paused past the delay threshold, its work not yet aboard is re-planned.',
    done: 'paused',
  },
  resume: { ask: null, done: 'resumed' },
};

export class Operator {
  // ctx: {api(), model(), robotsTable, refreshSoon(what), invalidate(parts)}
  constructor(ctx) {
    this.ctx = ctx;
    $('op-answer').addEventListener('click', (e) => {
      const b = e.target.closest('button[data-undo]');
      if (b) this.robot('recommission', b.getAttribute('data-undo'));
    });
    $('blocked-list').addEventListener('click', (e) => {
      const b = e.target.closest('button[data-reopen]');
      if (b) this.edge(false, b.getAttribute('data-from'), b.getAttribute('data-to'));
    });
    $('door-list').addEventListener('click', (e) => {
      const b = e.target.closest('button[data-door]');
      if (b) this.door(b.getAttribute('data-door'), b.getAttribute('data-act'));
    });
    $('block').addEventListener('click', () => this.edge(true));
    $('reopen').addEventListener('click', () => this.edge(false));
  }

  // The result of an action on robot `id`, in its row and in the line under the table.
  note(id, cls, text, undo) {
    const table = this.ctx.robotsTable;
    table.notes.set(id, { cls, text });
    table.update(id, this.ctx.model());
    const out = $('op-answer');
    out.className = cls;
    out.textContent = `${id}: ${text}`;
    if (undo) {
      out.append(' ', Object.assign(document.createElement('button'), { type: 'button', textContent: `Undo (recommission ${id})` }));
      out.lastChild.setAttribute('data-undo', id);
    }
  }

  async robot(act, id) {
    const what = ROBOT_ACTS[act];
    if (!what || (what.ask && !window.confirm(what.ask(id)))) return;
    const { api, model } = this.ctx;
    const r = await api().post(`/api/v1/robots/${encodeURIComponent(id)}/${act}`);
    if (!r.ok) {
      this.note(id, 'error', errorText(r));
      return;
    }
    if (act === 'pause' || act === 'resume') {
      // The answer is the robot: its row shows it at once, before the event arrives.
      if (r.data && r.data.id) model().setRobots([r.data]);
      const p = model().plans.get(id);
      if (p) p.paused = act === 'pause';
      this.note(id, 'ok', what.done);
    } else {
      const robot = model().robots.get(id);
      if (robot && act === 'decommission') robot.status = 'decommissioned';
      if (robot && act === 'recommission') robot.status = 'working';
      this.note(id, 'ok', `${what.done}; re-planned: ${r.data.revised.join(', ') || 'nobody'}`, act === 'decommission');
    }
    this.ctx.refreshSoon('schedule');
    this.ctx.refreshSoon('requests');
  }

  // Blocks (or reopens) the edge from–to (default: the two fields).
  async edge(block, from = $('edge-from').value.trim(), to = $('edge-to').value.trim()) {
    const out = $('op-answer');
    const verb = block ? 'Block' : 'Reopen';
    if (!from || !to) {
      out.className = 'error';
      out.textContent = `${verb}: ${!from ? 'From' : 'to'}: choose a node (type it or click an edge on the map)`;
      return;
    }
    const r = await this.ctx.api().post(`/api/v1/map/edges/${block ? 'block' : 'reopen'}`, { from, to });
    if (r.ok) {
      this.ctx.model().setMap(r.data);
      out.className = 'ok';
      out.textContent = `${from} – ${to} ${block ? 'blocked' : 'reopened'}.`;
      this.ctx.invalidate({ map: true });
      this.blockedList();
    } else {
      out.className = 'error';
      out.textContent = `${verb}: ${errorText(r)}`;
    }
  }

  // Closes or opens the door `name` (act: 'close' or 'open').
  async door(name, act) {
    const out = $('op-answer');
    const r = await this.ctx.api().post(`/api/v1/map/doors/${encodeURIComponent(name)}/${act}`);
    if (r.ok) {
      this.ctx.model().setMap(r.data);
      out.className = 'ok';
      out.textContent = `Door ${name} ${act === 'close' ? 'closed' : 'opened'}.`;
      this.ctx.invalidate({ map: true });
      this.blockedList();
    } else {
      out.className = 'error';
      out.textContent = `Door ${name}: ${errorText(r)}`;
    }
  }

  // The blocked edges, each with a Reopen button; the doors, each with Close or Open.
  blockedList() {
    this.doorList();
    const L = this.ctx.model().layout;
    const list = L ? L.blockedNames : [];
    $('blocked-list').innerHTML = list.length === 0 ? '<li class="muted">none</li>' : list.map(({ from, to }) =>
      `<li data-edge="${esc(from)} ${esc(to)}">${esc(from)} – ${esc(to)} <button type="button" data-reopen data-from="${esc(from)}" data-to="${esc(to)}" aria-label="Reopen ${esc(from)} – ${esc(to)}">Reopen</button></li>`).join('');
  }

  doorList() {
    const L = this.ctx.model().layout;
    const doors = L ? L.doors : [];
    $('doors').hidden = doors.length === 0;
    $('door-list').innerHTML = doors.map(({ name, closed }) => {
      const act = closed ? 'open' : 'close';
      const label = closed ? 'Open' : 'Close';
      return `<li data-door-row="${esc(name)}">${esc(name)} <span class="muted">${closed ? 'closed' : 'open'}</span> ` +
        `<button type="button" data-door="${esc(name)}" data-act="${act}" aria-label="${label} door ${esc(name)}">${label}</button></li>`;
    }).join('');
  }
}
