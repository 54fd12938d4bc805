'use strict';
// The transition system of help-supporting ALLIANCE, written from spec/ only
// (spec/model.md sections 2-6, spec/motivation.md, spec/handshake.md, spec/world.md).
//
// A state is a plain object; `tick` copies it and returns the next one. The environment's
// resolution of a tick is passed in as `env` = {faults, found, deliver, lose} (sets of
// fault indices, robot indices and channel indices). `tick` reports what happened through
// the `note` callback: note(kind, fields).

const NONE = -1;

// Message kinds, in their sort order (model.md 2.1).
const READY = 0, DECLARE = 1, REQUEST = 2, ACCEPT = 3, PREPARED = 4, START = 5, DONE = 6;
const KIND_NAMES = ['ready', 'declare', 'request', 'accept', 'prepared', 'start', 'done'];
const JOINTLY = 1;
const HEAVY = 0, FAULT = 1;

// Phases (model.md 2.2).
const IDLE = 0, SEARCH = 1, TRY = 2, PUSH = 3, WAIT = 4, PAIRED = 5, JOINT = 6,
  HELP_SEARCH = 7, HELP_READY = 8, HELP_JOINT = 9;
const PHASE_NAMES = ['idle', 'search', 'try', 'push', 'wait', 'paired', 'joint', 'help-search', 'help-ready', 'help-joint'];

const requesterPhase = ph => ph === WAIT || ph === PAIRED || ph === JOINT;
const searchPhase = ph => ph === SEARCH || ph === HELP_SEARCH;
const pushingPhase = ph => ph === TRY || ph === PUSH || ph === JOINT || ph === HELP_JOINT;

function msg(kind, sender, box = NONE, a = NONE, b = NONE) { return [kind, sender, box, a, b]; }

function cmpArr(x, y) {
  for (let q = 0; q < x.length; q++) {
    if (x[q] !== y[q]) return x[q] < y[q] ? -1 : 1;
  }
  return 0;
}
const copyKey = c => [c.to, ...c.msg, c.age];

class Geometry {
  constructor(sc) {
    this.n = sc.n;
    this.m = sc.m;
    this.slots = sc.m + sc.m * sc.n;
    this.pairs = sc.m * sc.n;
  }
  // (box, requester) of a slot; requester NONE for push(j)
  task(s) {
    if (s < this.m) return [s, NONE];
    const q = s - this.m;
    return [Math.floor(q / this.n), q % this.n];
  }
  help(j, k) { return this.m + j * this.n + k; }
  pair(j, k) { return j * this.n + k; }
}

function blankRobot(sc, i) {
  const g = new Geometry(sc);
  const p = sc.robots[i].p;
  return {
    behaviour: NONE, phase: IDLE, elapsed: 0, active_age: 0, send_age: 0,
    partner: NONE, partner_age: p.tau, rtype: HEAVY,
    m: new Array(g.slots).fill(0),
    done: new Array(sc.m).fill(0),
    by: new Array(g.slots).fill(NONE),
    age: new Array(g.slots).fill(p.tau),
    tenure: new Array(g.slots).fill(p.phi),
    req_age: new Array(g.pairs).fill(p.R),
    req_partner: new Array(g.pairs).fill(NONE),
    req_type: new Array(g.pairs).fill(HEAVY),
    reset_age: new Array(g.pairs).fill(p.reset_period),
  };
}

function cloneRobot(r) {
  return {
    ...r,
    m: r.m.slice(), done: r.done.slice(), by: r.by.slice(), age: r.age.slice(), tenure: r.tenure.slice(),
    req_age: r.req_age.slice(), req_partner: r.req_partner.slice(), req_type: r.req_type.slice(),
    reset_age: r.reset_age.slice(),
  };
}

function initialState(sc) {
  return {
    robots: sc.robots.map((_, i) => blankRobot(sc, i)),
    remaining: sc.boxes.map(b => b.distance),
    strength: sc.robots.map(r => r.strength),
    alive: sc.robots.map(() => 1),
    fired: sc.faults.map(() => 0),
    channel: [],
    losses_left: sc.lossBudget,
    clock: 0,
  };
}

function isTerminal(st) {
  return st.remaining.every(x => x === 0) || st.alive.every(a => a === 0);
}

// ---------------------------------------------------------------------------------------
// The items the environment resolves in the next tick (model.md 4.1).
function environmentItems(sc, st) {
  const T = st.clock + 1;
  const faults = [];
  sc.faults.forEach((f, idx) => {
    if (st.fired[idx] === 0 && st.alive[f.robot] === 1 && f.lo <= T && (f.hi === null || T <= f.hi)) {
      faults.push({ index: idx, forced: f.forced, hi: f.hi, T });
    }
  });
  const searches = [];
  for (let i = 0; i < sc.n; i++) {
    const r = st.robots[i];
    if (st.alive[i] !== 1 || !searchPhase(r.phase)) continue;
    const g = new Geometry(sc);
    const j = g.task(r.behaviour)[0];
    const sp = sc.robots[i].speed;
    const lo = Math.max(1, Math.ceil(sc.boxes[j].lo / sp));
    const hi = Math.max(1, Math.ceil(sc.boxes[j].hi / sp));
    const e = r.elapsed + 1;
    if (e >= lo) searches.push({ robot: i, forced: e >= hi, e, hi });
  }
  const copies = [];
  st.channel.forEach((c, x) => {
    if (c.age >= sc.dmin) copies.push({ index: x, mayHold: c.age < sc.dmax, mayLose: st.losses_left > 0, age: c.age });
  });
  return { faults, searches, copies, lossesLeft: st.losses_left };
}

// ---------------------------------------------------------------------------------------
// One tick (model.md section 3).
function tick(sc, st0, env, note, factors) {
  const g = new Geometry(sc);
  const { n, m } = g;
  const st = {
    robots: st0.robots.slice(), remaining: st0.remaining.slice(), strength: st0.strength.slice(),
    alive: st0.alive.slice(), fired: st0.fired.slice(), channel: null,
    losses_left: st0.losses_left, clock: st0.clock,
  };

  // 1. Faults, in ascending order.
  const partials = [];
  for (const f of [...env.faults].sort((a, b) => a - b)) {
    const F = sc.faults[f];
    st.fired[f] = 1;
    if (F.kind === 'crash') {
      st.alive[F.robot] = 0;
      st.robots[F.robot] = blankRobot(sc, F.robot);
      note('fault', { robot: F.robot, fault: 'crash' });
    } else {
      st.strength[F.robot] = Math.min(st.strength[F.robot], F.strength);
      partials.push(F.robot);
    }
  }
  // A partial fault's event carries the strength the robot has after this tick's faults
  // (two partial faults of one robot in one tick both report the final, lower value).
  for (const r of partials) note('fault', { robot: r, fault: 'partial', strength: st.strength[r] });

  // 2. Channel.
  const inbox = Array.from({ length: n }, () => []);
  const kept = [];
  let lost = 0;
  st0.channel.forEach((c, x) => {
    if (st.alive[c.to] === 0) return; // vanishes, not a loss
    if (env.deliver.has(x)) {
      inbox[c.to].push(c.msg);
      note('receive', { robot: c.to, msg: c.msg });
    } else if (env.lose.has(x)) {
      lost++;
    } else {
      kept.push({ to: c.to, msg: c.msg, age: c.age + 1 });
    }
  });

  // 3. Robots decide, in id order.
  const outbox = Array.from({ length: n }, () => []);
  for (let i = 0; i < n; i++) {
    if (st.alive[i] !== 1) continue;
    inbox[i].sort(cmpArr);
    // The `found` event is the environment's search end (world.md 3), logged even when 3f
    // ignores it because the robot releases or activates in this tick (see README.md).
    if (env.found.has(i) && searchPhase(st.robots[i].phase)) note('found', { robot: i, box: g.task(st.robots[i].behaviour)[0] });
    const res = decide(sc, g, st, i, inbox[i], env.found.has(i), note, factors);
    st.robots[i] = res.rec;
    outbox[i] = res.sent;
  }

  // 4. World push.
  const moved = new Array(m).fill(false);
  for (let j = 0; j < m; j++) {
    if (st.remaining[j] <= 0) continue;
    const P = [];
    for (let i = 0; i < n; i++) {
      const r = st.robots[i];
      if (st.alive[i] === 1 && pushingPhase(r.phase) && g.task(r.behaviour)[0] === j) P.push(i);
    }
    const w = sc.boxes[j].weight;
    let valid = false;
    if (P.length === 1) {
      const a = P[0];
      const ph = st.robots[a].phase;
      valid = (ph === TRY || ph === PUSH) && st.strength[a] >= w;
    } else if (P.length === 2) {
      for (const [a, b] of [[P[0], P[1]], [P[1], P[0]]]) {
        const ra = st.robots[a], rb = st.robots[b];
        if (ra.phase === JOINT && ra.partner === b && rb.phase === HELP_JOINT && rb.behaviour === g.help(j, a) &&
          st.strength[a] + st.strength[b] >= w) valid = true;
      }
    }
    if (valid) {
      st.remaining[j] -= 1;
      moved[j] = true;
      note('moved', { box: j, remaining: st.remaining[j] });
    }
  }

  // 5. Sensing.
  for (let i = 0; i < n; i++) {
    if (st.alive[i] !== 1) continue;
    const r0 = st.robots[i];
    if (!pushingPhase(r0.phase)) continue;
    const r = cloneRobot(r0);
    const [j, k] = g.task(r.behaviour);
    const p = sc.robots[i].p;
    if (st.remaining[j] === 0) {
      outbox[i] = [];
      if (k === NONE) outbox[i].push(msg(DONE, i, j));
      outbox[i].push(msg(READY, i));
      note('release', { robot: i, slot: r.behaviour });
      r.m[r.behaviour] = 0;
      r.done[j] = 1;
      r.behaviour = NONE;
      r.phase = IDLE;
      r.partner = NONE;
      r.partner_age = p.tau;
      r.active_age = 0;
      r.send_age = 0;
      r.rtype = HEAVY;
    } else if (moved[j]) {
      if (r.phase === TRY) r.phase = PUSH;
    } else if (r.phase === TRY || r.phase === PUSH) {
      const t = r.phase === TRY ? HEAVY : FAULT;
      outbox[i].push(msg(REQUEST, i, j, t, NONE));
      r.rtype = t;
      r.phase = WAIT;
      r.send_age = 0;
    }
    st.robots[i] = r;
  }

  // 6. New copies.
  const channel = kept;
  for (let i = 0; i < n; i++) {
    for (const mm of outbox[i]) {
      note('send', { robot: i, msg: mm });
      for (let k = 0; k < n; k++) {
        if (k !== i && st.alive[k] === 1) channel.push({ to: k, msg: mm, age: 0 });
      }
    }
  }

  // 7. Bookkeeping.
  channel.sort((a, b) => cmpArr(copyKey(a), copyKey(b)));
  st.channel = channel;
  st.losses_left -= lost;
  st.clock = Math.min(st.clock + 1, sc.C);
  return st;
}

// Robot i's update (model.md 3a-3g). Returns the new record and the messages it sends.
function decide(sc, g, st, i, inbox, found, note, factors) {
  const { n, m } = g;
  const me = sc.robots[i];
  const p = me.p;
  const R = p.R;
  const r = cloneRobot(st.robots[i]);

  // 3a. Ageing.
  for (let s = 0; s < g.slots; s++) {
    r.age[s] = Math.min(r.age[s] + 1, p.tau);
    r.tenure[s] = Math.min(r.tenure[s] + 1, p.phi);
  }
  for (let q = 0; q < g.pairs; q++) {
    r.req_age[q] = Math.min(r.req_age[q] + 1, R);
    r.reset_age[q] = Math.min(r.reset_age[q] + 1, p.reset_period);
  }
  r.active_age = Math.min(r.active_age + 1, p.lam + 1);
  r.partner_age = Math.min(r.partner_age + 1, p.tau);
  r.elapsed = searchPhase(r.phase) ? r.elapsed + 1 : 0;
  for (let s = 0; s < g.slots; s++) {
    if (r.age[s] >= p.tau) { r.by[s] = NONE; r.tenure[s] = p.phi; }
  }
  for (let q = 0; q < g.pairs; q++) {
    if (r.req_age[q] >= R) { r.req_partner[q] = NONE; r.req_type[q] = HEAVY; }
  }
  const newEpisode = new Array(g.slots).fill(false);
  const b = r.behaviour; // fixed through 3b-3d
  const ownBox = b === NONE ? NONE : g.task(b)[0];
  const rtype0 = r.rtype;
  let sent = [];

  const hear = (s, x) => {
    if (r.by[s] === NONE || x < r.by[s]) {
      r.by[s] = x; r.age[s] = 0; r.tenure[s] = 0; newEpisode[s] = true;
    } else if (r.by[s] === x) {
      r.age[s] = 0;
    }
  };
  const lowerRequestFor = (j) => {
    for (let k2 = 0; k2 < i; k2++) if (r.req_age[g.pair(j, k2)] < p.tau) return true;
    return false;
  };
  const offer = (x, j) => {
    if (!requesterPhase(r.phase) || j !== ownBox) return;
    if (r.partner === NONE && lowerRequestFor(j)) return; // D26
    if (r.partner === NONE) {
      r.partner = x; r.partner_age = 0; r.phase = PAIRED;
      sent.push(msg(REQUEST, i, j, rtype0, x));
    } else if (r.partner === x) {
      r.partner_age = 0;
    }
  };

  // 3b. Hearing.
  for (const [kind, x, j, a, bb] of inbox) {
    switch (kind) {
      case READY:
        for (let s = 0; s < g.slots; s++) {
          if (r.by[s] === x) { r.by[s] = NONE; r.age[s] = p.tau; r.tenure[s] = p.phi; }
        }
        for (let j2 = 0; j2 < m; j2++) {
          r.req_age[g.pair(j2, x)] = R;
          r.req_partner[g.pair(j2, x)] = NONE;
        }
        if (r.partner === x) { r.partner = NONE; r.phase = WAIT; }
        break;
      case DECLARE:
        if (a === NONE) hear(j, x);
        else if (a === i) {
          offer(x, j);
          if (bb === JOINTLY && r.partner === x && r.phase === PAIRED) r.phase = JOINT;
        } else hear(g.help(j, a), x);
        break;
      case REQUEST: {
        hear(j, x);
        const q = g.pair(j, x);
        r.req_age[q] = 0; r.req_type[q] = a; r.req_partner[q] = bb;
        break;
      }
      case ACCEPT:
        if (a === i) offer(x, j);
        else { hear(g.help(j, a), x); r.reset_age[g.pair(j, a)] = 0; }
        break;
      case PREPARED:
        if (a !== i) hear(g.help(j, a), x);
        else {
          offer(x, j);
          if (r.partner === x && (r.phase === PAIRED || r.phase === JOINT) && j === ownBox) {
            sent.push(msg(START, i, j, x));
            r.phase = JOINT;
          }
        }
        break;
      case START: {
        hear(j, x);
        const q = g.pair(j, x);
        if (r.req_age[q] < R) r.req_partner[q] = a;
        if (a === i && r.phase === HELP_READY && b === g.help(j, x)) r.phase = HELP_JOINT;
        break;
      }
      case DONE:
        r.done[j] = 1;
        break;
      default:
        throw new Error(`unknown message kind ${kind}`);
    }
  }

  // 3c. Partner liveness (D12).
  if ((r.phase === PAIRED || r.phase === JOINT) && r.partner_age >= p.tau) {
    r.partner = NONE;
    r.phase = WAIT;
    sent.push(msg(REQUEST, i, ownBox, rtype0, NONE));
  }

  // 3d. Equation (1).
  const strength = st.strength[i];
  const prio = j => sc.boxes[j].priority;
  const prioB = b === NONE ? null : prio(ownBox);
  const mNew = r.m.slice();
  for (let s = 0; s < g.slots; s++) {
    const [j, k] = g.task(s);
    if (k === i) { mNew[s] = 0; continue; }
    const isHelp = k !== NONE;
    const q = isHelp ? g.pair(j, k) : NONE;
    const slow = r.by[s] !== NONE && r.age[s] < p.tau && r.tenure[s] < p.phi;
    const rate = slow ? p.delta_slow : p.delta_fast;
    const imp = isHelp ? rate * sc.boxes[j].criticality * me.efficiency * p.tw[r.req_type[q]] : rate;
    let sf;
    if (r.done[j] === 1 || strength <= 0) sf = 0;
    else if (!isHelp) {
      if (s === b) sf = 1;
      else {
        sf = 1;
        for (let k2 = 0; k2 < n; k2++) if (k2 !== i && r.req_age[g.pair(j, k2)] < p.tau) { sf = 0; break; }
      }
    } else {
      sf = (r.req_age[q] < p.tau && (r.req_partner[q] === NONE || r.req_partner[q] === i)) ? 1 : 0;
      if (sf) {
        for (let k2 = 0; k2 < k; k2++) if (k2 !== i && r.req_age[g.pair(j, k2)] < p.tau) { sf = 0; break; }
      }
    }
    let supp = 0;
    if (b === NONE || s === b || prio(j) > prioB) supp = 1;
    else if (prio(j) === prioB && r.phase === WAIT && isHelp && k < i && (j === ownBox || r.active_age > p.psi)) supp = 1;
    let reset;
    if (s === b) reset = 1;
    else if (!isHelp) reset = newEpisode[s] ? 0 : 1;
    else reset = r.reset_age[q] < p.reset_period ? 0 : 1;
    const hr = isHelp && r.req_age[q] < p.help_interval ? p.help_value : 0;
    let acq = 1;
    if (s === b) {
      if (r.active_age > p.lam) acq = 0;
      else if (r.active_age > p.psi && r.by[s] !== NONE && r.by[s] < i && r.age[s] < p.tau &&
        (!isHelp || r.req_partner[q] !== i)) acq = 0;
    }
    mNew[s] = Math.min(p.theta, (r.m[s] + imp) * sf * supp * reset * (1 + hr) * acq);
    if (factors && (s === b || r.m[s] !== 0 || mNew[s] !== 0 || (isHelp && sf === 1))) {
      factors.push({ robot: i, slot: s, prev: r.m[s], imp, sf, supp, reset, hr, acq, m: mNew[s] });
    }
  }
  r.m = mNew;

  // 3e. Release and activation.
  if (r.behaviour !== NONE && r.m[r.behaviour] === 0) {
    note('release', { robot: i, slot: r.behaviour });
    r.behaviour = NONE;
    r.phase = IDLE;
    r.partner = NONE;
    sent = [msg(READY, i)];
  }
  const candidates = [];
  for (let s = 0; s < g.slots; s++) {
    if (s !== r.behaviour && r.m[s] >= p.theta) candidates.push(s);
  }
  r.send_age = Math.min(r.send_age + 1, p.sendCap);
  if (candidates.length > 0) {
    const key = s => {
      const [j, k] = g.task(s);
      const rot = ((j - i) % m + m) % m;
      return k === NONE ? [-prio(j), 1, rot, NONE] : [-prio(j), 0, rot, k];
    };
    let best = candidates[0];
    for (const s of candidates) if (cmpArr(key(s), key(best)) < 0) best = s;
    if (r.behaviour !== NONE) {
      note('release', { robot: i, slot: r.behaviour });
      r.m[r.behaviour] = 0;
      sent = [msg(READY, i)];
    }
    for (const s of candidates) if (s !== best) r.m[s] = 0;
    r.behaviour = best;
    r.partner = NONE;
    r.active_age = 0;
    r.send_age = 0;
    r.elapsed = 0;
    note('activate', { robot: i, slot: best });
    const [j, k] = g.task(best);
    if (k === NONE) { r.phase = SEARCH; sent.push(msg(DECLARE, i, j, NONE, NONE)); } else { r.phase = HELP_SEARCH; sent.push(msg(ACCEPT, i, j, k)); }
  } else if (r.behaviour !== NONE) {
    // 3f. Handshake progress and periodic sends.
    const [j, k] = g.task(r.behaviour);
    if (found && r.phase === SEARCH) {
      r.phase = TRY;
    } else if (found && r.phase === HELP_SEARCH) {
      r.phase = HELP_READY;
      r.send_age = 0;
      sent.push(msg(PREPARED, i, j, k));
    }
    const req = requesterPhase(r.phase);
    const period = req ? p.request_period : p.broadcast_period;
    let periodic;
    if (req) periodic = msg(REQUEST, i, j, r.rtype, r.partner);
    else if (r.phase === HELP_READY) periodic = msg(PREPARED, i, j, k);
    else if (r.phase === HELP_JOINT) periodic = msg(DECLARE, i, j, k, JOINTLY);
    else periodic = msg(DECLARE, i, j, k, NONE);
    if (sent.some(mm => mm[0] === periodic[0])) r.send_age = 0;
    else if (r.send_age >= period) { r.send_age = 0; sent.push(periodic); }
  }

  // 3g. Write-back, normalised.
  if (!searchPhase(r.phase)) r.elapsed = 0;
  if (r.behaviour === NONE) { r.active_age = 0; r.send_age = 0; }
  if (r.partner === NONE) r.partner_age = p.tau;
  if (!requesterPhase(r.phase)) r.rtype = HEAVY;
  return { rec: r, sent };
}

module.exports = {
  NONE, KIND_NAMES, PHASE_NAMES, JOINTLY, Geometry,
  READY, DECLARE, REQUEST, ACCEPT, PREPARED, START, DONE,
  initialState, isTerminal, environmentItems, tick, blankRobot,
};
