#!/usr/bin/env node
'use strict';
// A self-check, not part of the implementation: replay the environment's choices that the
// reference simulator PRINTS (its timeline, `help-alliance simulate`; only its output is read)
// through this implementation's model, and compare every tick: each robot's behaviour, phase
// and partner, the motivation values printed, the messages sent, and the boxes.
//
//   help-alliance simulate SCENARIO --seed N > timeline.txt
//   node tests/independent-js/compare-timeline.js SCENARIO timeline.txt
//
// Exit 0 when every tick agrees, 1 at the first disagreement (printed).

const fs = require('fs');
const path = require('path');
const { loadScenario } = require(path.join(__dirname, 'scenario.js'));
const M = require(path.join(__dirname, 'model.js'));

const [scFile, tlFile] = process.argv.slice(2);
const sc = loadScenario(scFile);
const g = new M.Geometry(sc);
const rn = i => sc.robots[i].name;
const bn = j => sc.boxes[j].name;

function renderMsg(mm) {
  const [k, x, j, a, b] = mm;
  switch (k) {
    case M.READY: return `ready(${rn(x)})`;
    case M.DECLARE: return a === M.NONE ? `declare(${rn(x)} ${bn(j)})` : `declare(${rn(x)} ${bn(j)} for ${rn(a)}${b === M.JOINTLY ? ' jointly' : ''})`;
    case M.REQUEST: return `request(${rn(x)} ${bn(j)} ${a === 0 ? 'heavy' : 'fault'} partner ${b === M.NONE ? 'none' : rn(b)})`;
    case M.ACCEPT: return `accept(${rn(x)} ${bn(j)} for ${rn(a)})`;
    case M.PREPARED: return `prepared(${rn(x)} ${bn(j)} for ${rn(a)})`;
    case M.START: return `start(${rn(x)} ${bn(j)} helper ${rn(a)})`;
    case M.DONE: return `done(${rn(x)} ${bn(j)})`;
  }
  throw new Error('bad kind');
}
function renderSlot(s) {
  const [j, k] = g.task(s);
  return k === M.NONE ? `push ${bn(j)}` : `help ${bn(j)} of ${rn(k)}`;
}
function splitList(text) {
  // items are "kind(...)" or "kind(...)->rX", separated by ", "
  const out = [];
  let depth = 0, cur = '';
  for (let q = 0; q < text.length; q++) {
    const c = text[q];
    if (c === '(') depth++;
    if (c === ')') depth--;
    if (c === ',' && depth === 0) { out.push(cur.trim()); cur = ''; continue; }
    cur += c;
  }
  if (cur.trim()) out.push(cur.trim());
  return out;
}

// ---- parse the timeline ----
const ticks = [];
let cur = null;
for (const line of fs.readFileSync(tlFile, 'utf8').split('\n')) {
  let mm;
  if ((mm = /^t=(\d+)$/.exec(line))) { cur = { t: Number(mm[1]), robots: {}, faults: [], delivered: [], lost: [], sent: [], boxes: null }; ticks.push(cur); continue; }
  if (!cur) continue;
  if ((mm = /^  (fault|delivered|lost|sent|boxes)\s+(.*)$/.exec(line))) {
    const [, what, rest] = mm;
    if (what === 'fault') cur.faults.push(...rest.split(/,\s*(?=\S+:)/));
    else if (what === 'boxes') cur.boxes = rest.trim();
    else cur[what].push(...splitList(rest));
    continue;
  }
  if ((mm = /^  (\S+)\s+crashed\s*$/.exec(line))) { cur.robots[mm[1]] = { crashed: true }; continue; }
  if ((mm = /^  (\S+)\s+(idle|push \S+|help \S+ of \S+)\s+(\S+)\s*(?:partner (\S+)\s*)?(.*)$/.exec(line))) {
    const mot = {};
    for (const e of mm[5].split(/;\s*/)) {
      const f = /^(push \S+|help \S+ of \S+)=(\d+)/.exec(e.trim());
      // a slot the tick zeroed after equation (1) shows equation (1)'s value last: `= 6, preempted]`
      const eq = / = (\d+), (?:preempted|inhibited|done)\]$/.exec(e.trim());
      if (f) mot[f[1]] = Number(eq ? eq[1] : f[2]);
    }
    cur.robots[mm[1]] = { behaviour: mm[2], phase: mm[3], partner: mm[4] || null, mot, raw: mm[5] };
  }
}

// ---- replay ----
let st = M.initialState(sc);
let prev = null;
const hidden = [];
function fail(t, what) {
  console.log(`${path.basename(scFile)} ${path.basename(tlFile)}: DIFFER at t=${t}: ${what}`);
  process.exit(1);
}
for (const T of ticks) {
  const items = M.environmentItems(sc, st);
  const env = { faults: new Set(), found: new Set(), deliver: new Set(), lose: new Set() };
  for (const f of T.faults) {
    const mm = /^(\S+): (partial|crash)(?: fault, strength (\d+))?/.exec(f);
    if (!mm) fail(T.t, `cannot read fault '${f}'`);
    const it = items.faults.find(x => rn(sc.faults[x.index].robot) === mm[1] && sc.faults[x.index].kind === mm[2] &&
      (mm[3] === undefined || sc.faults[x.index].strength === Number(mm[3])) && !env.faults.has(x.index));
    if (!it) fail(T.t, `the reference injects '${f}', which is not an item here`);
    env.faults.add(it.index);
  }
  for (const f of items.faults) if (f.forced && !env.faults.has(f.index)) fail(T.t, `forced fault ${f.index} not injected by the reference`);
  for (const [list, set] of [[T.delivered, env.deliver], [T.lost, env.lose]]) {
    for (const d of list) {
      const mm = /^(.*)->(\S+)$/.exec(d);
      // among identical copies, take the oldest (the one that may be forced)
      let idx = -1;
      st.channel.forEach((c, x) => {
        if (!env.deliver.has(x) && !env.lose.has(x) && c.age >= sc.dmin && rn(c.to) === mm[2] && renderMsg(c.msg) === mm[1] &&
          (idx < 0 || c.age > st.channel[idx].age)) idx = x;
      });
      if (idx < 0) fail(T.t, `the reference ${set === env.deliver ? 'delivers' : 'loses'} ${d}, which is not in this channel`);
      set.add(idx);
    }
  }
  for (const c of items.copies) {
    if (!c.mayHold && !env.deliver.has(c.index) && !env.lose.has(c.index) && st.alive[st.channel[c.index].to]) {
      fail(T.t, `copy ${renderMsg(st.channel[c.index].msg)}->${rn(st.channel[c.index].to)} is at delay_max but the reference neither delivers nor loses it`);
    }
  }
  for (const s of items.searches) {
    const r = st.robots[s.robot];
    const ref = T.robots[rn(s.robot)];
    const same = ref && !ref.crashed && ref.behaviour === renderSlot(r.behaviour) && ref.phase === M.PHASE_NAMES[r.phase];
    if (s.forced || !same) env.found.add(s.robot);
  }
  const sent = [];
  const factors = [];
  const silent = [];
  st = M.tick(sc, st, env, (kind, f) => { if (kind === 'send') sent.push([f.robot, renderMsg(f.msg)]); }, factors);
  // the reference's timeline lists a message only if some live robot gets a copy of it
  const sentShown = sent.filter(([i]) => st.alive.some((a, k) => a && k !== i)).map(x => x[1]);
  const sentHidden = sent.filter(([i]) => !st.alive.some((a, k) => a && k !== i)).map(x => x[1]);
  if (sentHidden.length) hidden.push(`t=${T.t}: ${sentHidden.join(', ')}`);
  // compare
  for (let i = 0; i < sc.n; i++) {
    const ref = T.robots[rn(i)];
    if (!ref) fail(T.t, `no line for ${rn(i)}`);
    if (ref.crashed) { if (st.alive[i]) fail(T.t, `${rn(i)} crashed in the reference only`); continue; }
    if (!st.alive[i]) fail(T.t, `${rn(i)} crashed here only`);
    const r = st.robots[i];
    const mine = r.behaviour === M.NONE ? 'idle' : renderSlot(r.behaviour);
    if (mine !== ref.behaviour) fail(T.t, `${rn(i)} behaviour: reference '${ref.behaviour}', here '${mine}'`);
    if (M.PHASE_NAMES[r.phase] !== ref.phase) fail(T.t, `${rn(i)} phase: reference '${ref.phase}', here '${M.PHASE_NAMES[r.phase]}'`);
    const myPartner = r.partner === M.NONE ? null : rn(r.partner);
    if (myPartner !== ref.partner) fail(T.t, `${rn(i)} partner: reference ${ref.partner}, here ${myPartner}`);
    const myMot = {};
    for (const f of factors) if (f.robot === i) myMot[renderSlot(f.slot)] = f.m;
    const a = JSON.stringify(Object.entries(myMot).sort());
    const b = JSON.stringify(Object.entries(ref.mot).sort());
    if (a !== b) fail(T.t, `${rn(i)} factor rows: reference ${b} (${ref.raw}), here ${a} ${JSON.stringify(factors.filter(f => f.robot === i))}`);
  }
  // the timeline prints each distinct message once (two equal starts appear once)
  const s1 = [...new Set(sentShown)].sort().join(' | '), s2 = [...new Set(T.sent)].sort().join(' | ');
  if (s1 !== s2) fail(T.t, `sent: reference [${s2}], here [${s1}]`);
  const boxes = sc.boxes.map((b, j) => `${b.name}:${st.remaining[j]}`).join(' ');
  if (T.boxes !== null && boxes !== T.boxes) fail(T.t, `boxes: reference ${T.boxes}, here ${boxes}`);
  prev = T;
}
console.log(`${path.basename(scFile)} ${path.basename(tlFile)}: ${ticks.length} ticks agree${M.isTerminal(st) ? ' (terminal)' : ''}` +
  (hidden.length ? ` [${hidden.length} ticks with messages no live robot receives, not in the reference's timeline]` : ''));
