#!/usr/bin/env node
'use strict';
// node tests/independent-js/run.js SCENARIO.yaml --seed N [--ticks T]
//
// Simulates one run of the scenario with a seeded environment and writes its event log
// (spec/event-log.md) to stdout. Exit 0 when the run ends (mission over or tick budget spent),
// exit 2 with a one-line message on stderr for bad arguments or an unreadable scenario.

const path = require('path');
const { loadScenario, ScenarioError } = require(path.join(__dirname, 'scenario.js'));
const M = require(path.join(__dirname, 'model.js'));

const USAGE = 'usage: node run.js SCENARIO.yaml --seed N [--ticks T]';

function fail(message) {
  process.stderr.write(message.replace(/\n/g, ' ') + '\n');
  process.exit(2);
}

function parseArgs(argv) {
  let file = null, seed = null, ticks = null;
  const intArg = (name, text, min) => {
    if (text === undefined) fail(`run.js: ${name} needs a value (${USAGE})`);
    if (!/^[-+]?[0-9]+$/.test(text)) fail(`run.js: ${name} expects an integer, found '${text}'`);
    const v = Number(text);
    if (!Number.isSafeInteger(v) || v < min) fail(`run.js: ${name} expects an integer >= ${min}, found ${text}`);
    return v;
  };
  for (let k = 0; k < argv.length; k++) {
    const a = argv[k];
    let mm;
    if (a === '-h' || a === '--help') { process.stdout.write(USAGE + '\n'); process.exit(0); }
    if (a === '--seed') seed = intArg('--seed', argv[++k], 0);
    else if ((mm = /^--seed=(.*)$/.exec(a))) seed = intArg('--seed', mm[1], 0);
    else if (a === '--ticks') ticks = intArg('--ticks', argv[++k], 0);
    else if ((mm = /^--ticks=(.*)$/.exec(a))) ticks = intArg('--ticks', mm[1], 0);
    else if (a.startsWith('-') && a !== '-') fail(`run.js: unknown option ${a} (${USAGE})`);
    else if (file === null) file = a;
    else fail(`run.js: unexpected argument '${a}' (${USAGE})`);
  }
  if (file === null) fail(`run.js: missing the scenario file (${USAGE})`);
  if (seed === null) fail(`run.js: missing --seed N (${USAGE})`);
  return { file, seed, ticks };
}

// mulberry32, seeded through a splitmix-style scramble of the (possibly large) seed.
function makeRng(seed) {
  let h = 0x9e3779b9 ^ (seed % 0x100000000);
  h = Math.imul(h ^ (h >>> 16), 0x85ebca6b);
  h = Math.imul(h ^ (h >>> 13), 0xc2b2ae35);
  h ^= Math.floor(seed / 0x100000000);
  let a = (h ^ (h >>> 16)) >>> 0;
  return function rand() {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

// Pick one resolution of the tick among exactly what model.md 4.1 allows.
function chooseEnvironment(sc, st, rand, budget, tickNo) {
  const items = M.environmentItems(sc, st);
  const env = { faults: new Set(), found: new Set(), deliver: new Set(), lose: new Set() };
  if (process.env.INDEPENDENT_JS_FIRST_CHOICE === '1') {
    // test hook: the first choice of model.md 4.2 (no optional fault, every search that may
    // end ends, every copy that may be delivered is delivered)
    for (const f of items.faults) if (f.forced) env.faults.add(f.index);
    // INDEPENDENT_JS_LATE_SEARCH=1: searches end only when forced
    for (const s of items.searches) if (s.forced || process.env.INDEPENDENT_JS_LATE_SEARCH !== '1') env.found.add(s.robot);
    // INDEPENDENT_JS_LOSE="T/kind/sender/receiver,...": lose those copies in tick T instead
    const lose = (process.env.INDEPENDENT_JS_LOSE || '').split(',').filter(Boolean).map(x => x.split('/'));
    for (const c of items.copies) {
      const cp = st.channel[c.index];
      const hit = lose.some(([T, kind, from, to]) => Number(T) === tickNo && M.KIND_NAMES[cp.msg[0]] === kind &&
        sc.robots[cp.msg[1]].name === from && sc.robots[cp.to].name === to);
      (hit ? env.lose : env.deliver).add(c.index);
    }
    return env;
  }
  for (const f of items.faults) {
    if (f.forced) { env.faults.add(f.index); continue; }
    const end = f.hi === null ? Math.max(budget, f.T) : f.hi;
    if (rand() < 1 / (end - f.T + 1)) env.faults.add(f.index);
  }
  for (const s of items.searches) {
    if (s.forced || rand() < 1 / (s.hi - s.e + 1)) env.found.add(s.robot);
  }
  let losses = items.lossesLeft;
  for (const c of items.copies) {
    if (c.mayLose && losses > 0 && rand() < sc.lossProbability) { env.lose.add(c.index); losses--; continue; }
    if (!c.mayHold || rand() < 1 / (sc.dmax - c.age + 1)) env.deliver.add(c.index);
    // else held
  }
  return env;
}

function main() {
  const args = parseArgs(process.argv.slice(2));
  let sc;
  try {
    sc = loadScenario(args.file);
  } catch (e) {
    if (e instanceof ScenarioError) fail(e.message);
    fail(`${args.file}: cannot read the scenario: ${e.message}`);
  }
  const budget = args.ticks === null ? sc.ticks : args.ticks;
  const rand = makeRng(args.seed);
  const g = new M.Geometry(sc);
  const rname = i => sc.robots[i].name;
  const bname = j => sc.boxes[j].name;
  const out = [];
  const emit = o => out.push(JSON.stringify(o));

  emit({
    kind: 'header', format: 'help-alliance-events', version: 1, scenario: sc.name,
    complete: ['send', 'receive', 'activate', 'release', 'found', 'fault', 'moved'], gaps: [],
    source: `help-alliance independent-js (tests/independent-js/run.js, written from spec/ alone), seed ${args.seed}`,
  });

  const behaviourFields = s => {
    const [j, k] = g.task(s);
    return k === M.NONE ? { task: 'push', box: bname(j) } : { task: 'help', box: bname(j), requester: rname(k) };
  };
  const messageFields = mm => {
    const [kind, , j, a, b] = mm;
    switch (kind) {
      case M.READY: return { message: 'ready' };
      case M.DECLARE: return { message: 'declare', box: bname(j), requester: a === M.NONE ? null : rname(a), jointly: b === M.JOINTLY };
      case M.REQUEST: return { message: 'request', box: bname(j), type: a === 0 ? 'heavy' : 'fault', partner: b === M.NONE ? null : rname(b) };
      case M.ACCEPT: return { message: 'accept', box: bname(j), requester: rname(a) };
      case M.PREPARED: return { message: 'prepared', box: bname(j), requester: rname(a) };
      case M.START: return { message: 'start', box: bname(j), helper: rname(a) };
      case M.DONE: return { message: 'done', box: bname(j) };
      default: throw new Error('bad message kind');
    }
  };

  let st = M.initialState(sc);
  let t = 0;
  while (t < budget && !M.isTerminal(st)) {
    t++;
    const env = chooseEnvironment(sc, st, rand, budget, t);
    const note = (kind, f) => {
      switch (kind) {
        case 'fault':
          emit(f.fault === 'crash'
            ? { tick: t, robot: rname(f.robot), kind: 'fault', fault: 'crash' }
            : { tick: t, robot: rname(f.robot), kind: 'fault', fault: 'partial', strength: f.strength });
          break;
        case 'receive':
          emit({ tick: t, robot: rname(f.robot), kind: 'receive', from: rname(f.msg[1]), ...messageFields(f.msg) });
          break;
        case 'send':
          emit({ tick: t, robot: rname(f.robot), kind: 'send', ...messageFields(f.msg) });
          break;
        case 'activate':
        case 'release':
          emit({ tick: t, robot: rname(f.robot), kind, ...behaviourFields(f.slot) });
          break;
        case 'found':
          emit({ tick: t, robot: rname(f.robot), kind: 'found', box: bname(f.box) });
          break;
        case 'moved':
          emit({ tick: t, kind: 'moved', box: bname(f.box), remaining: f.remaining });
          break;
        default: throw new Error(`unknown note ${kind}`);
      }
    };
    st = M.tick(sc, st, env, note);
    // motivation at the end of the tick: every non-zero slot, and the active one
    for (let i = 0; i < sc.n; i++) {
      if (st.alive[i] !== 1) continue;
      const r = st.robots[i];
      for (let s = 0; s < g.slots; s++) {
        if (r.m[s] !== 0 || s === r.behaviour) {
          emit({ tick: t, robot: rname(i), kind: 'motivation', ...behaviourFields(s), value: r.m[s] });
        }
      }
    }
    if (out.length > 4096) { process.stdout.write(out.join('\n') + '\n'); out.length = 0; }
  }
  emit({ tick: t, kind: 'end' });
  process.stdout.write(out.join('\n') + '\n');
}

main();
