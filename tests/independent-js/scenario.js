'use strict';
// Loading a scenario: YAML subset -> schema checks -> defaults and merging -> semantic rules
// (spec/scenario-format.md sections 2 and 3). Errors are one line:
//   <file>:<line>: <field path>: expected <what>, found <what>

const fs = require('fs');
const { parse, YAMLError, YFloat, YDate, LINES } = require('./yaml.js');

class ScenarioError extends Error {}

const PARAM_DEFAULTS = {
  theta: 6, delta_fast: 2, delta_slow: 1, tau: 8, phi: 6, psi: 4, lambda: 60,
  broadcast_period: 2, request_period: 2, reset_period: 6, help_interval: 4, help_value: 1,
};
const PARAM_MIN = {
  theta: 1, delta_fast: 1, delta_slow: 1, tau: 1, phi: 1, psi: 0, lambda: 1,
  broadcast_period: 1, request_period: 1, reset_period: 1, help_interval: 1, help_value: 1,
};
const PARAM_KEYS = [...Object.keys(PARAM_DEFAULTS), 'type_weight'];

function describe(v) {
  if (v === undefined) return 'nothing: the field is missing';
  if (v === null) return 'null';
  if (v === true || v === false) return `the boolean ${v} (a boolean is not a number)`;
  if (typeof v === 'number') return String(v);
  if (v instanceof YFloat) {
    if (Number.isInteger(v.value)) return `${v.text} (a number with a decimal point; write ${v.value})`;
    return v.text;
  }
  if (v instanceof YDate) return `the date ${v.text}`;
  if (typeof v === 'string') return `the string '${v}'`;
  if (Array.isArray(v)) return `a list of ${v.length} item${v.length === 1 ? '' : 's'}`;
  return 'a mapping';
}

function loadScenario(file) {
  let buf;
  try {
    const stat = fs.statSync(file);
    if (stat.isDirectory()) throw new ScenarioError(`${file}: cannot read the scenario: it is a directory`);
    buf = fs.readFileSync(file);
  } catch (e) {
    if (e instanceof ScenarioError) throw e;
    if (e.code === 'ENOENT') throw new ScenarioError(`${file}: cannot read the scenario: no such file`);
    throw new ScenarioError(`${file}: cannot read the scenario: ${e.message}`);
  }
  let text;
  try {
    text = new TextDecoder('utf-8', { fatal: true }).decode(buf);
  } catch (e) {
    // find the offending byte
    let off = 0;
    for (; off < buf.length; off++) {
      try { new TextDecoder('utf-8', { fatal: true }).decode(buf.subarray(0, off + 1)); } catch (e2) {
        // might be an incomplete sequence; check whether a longer prefix fixes it
        let ok = false;
        for (let e3 = off + 2; e3 <= Math.min(buf.length, off + 4); e3++) {
          try { new TextDecoder('utf-8', { fatal: true }).decode(buf.subarray(0, e3)); ok = true; break; } catch (e4) { /* keep looking */ }
        }
        if (!ok) break;
      }
    }
    const line = buf.subarray(0, off).toString('latin1').split('\n').length;
    throw new ScenarioError(`${file}:${line}: expected UTF-8 text, found the byte 0x${(buf[off] || 0).toString(16).padStart(2, '0')} (offset ${off}), which is not UTF-8`);
  }
  return parseScenario(text, file);
}

function parseScenario(text, file) {
  let doc;
  try {
    doc = parse(text);
  } catch (e) {
    if (e instanceof YAMLError) throw new ScenarioError(`${file}:${e.line || 1}: ${e.kind}: ${e.message}`);
    throw e;
  }
  if (doc.empty || doc.value === null || doc.value === undefined) {
    throw new ScenarioError(`${file}:1: expected a scenario (a mapping with name, robots and boxes), found an empty document`);
  }
  const top = doc.value;
  if (typeof top !== 'object' || Array.isArray(top) || top instanceof YFloat || top instanceof YDate) {
    throw new ScenarioError(`${file}:1: expected a mapping at the top level (name, robots, boxes, ...), found ${describe(top)}`);
  }

  // Collect schema problems, then report the first by (line, path).
  const problems = [];
  function lineOf(container, key) {
    const info = LINES.get(container);
    if (!info) return 1;
    if (Array.isArray(container)) return info.items && info.items[key] != null ? info.items[key] : info.line;
    return info.keys && info.keys[key] != null ? info.keys[key] : info.line;
  }
  function add(line, path, what, found, missing) {
    problems.push({ line, path, msg: `${file}:${line}: ${path}: expected ${what}, found ${found}`, missing: !!missing });
  }
  const isMap = v => v !== null && typeof v === 'object' && !Array.isArray(v) && !(v instanceof YFloat) && !(v instanceof YDate);
  const isInt = v => typeof v === 'number' && Number.isInteger(v);
  const join = (p, k) => (p ? (/^[A-Za-z_][A-Za-z0-9_]*$/.test(k) ? `${p}.${k}` : `${p}['${k}']`) : k);

  function checkFields(obj, path, allowed, required) {
    for (const k of Object.keys(obj)) {
      if (!allowed.includes(k)) {
        const list = allowed.length > 1 ? `${allowed.slice(0, -1).join(', ')} or ${allowed[allowed.length - 1]}` : allowed[0];
        const near = allowed.find(a => similar(a, k));
        add(lineOf(obj, k), join(path, k), `one of the fields ${list}`, `the unknown field ${k}${near ? ` (did you mean ${near}?)` : ''}`);
      }
    }
    for (const k of required) {
      if (!(k in obj)) {
        const info = LINES.get(obj);
        add(endLine(obj, info), join(path, k), `${REQUIRED_WHAT[k] || 'a value'} (required)`, describe(undefined), true);
      }
    }
  }
  function endLine(obj, info) {
    // a missing field is reported at the line where the enclosing mapping starts
    return info ? info.line : 1;
  }
  const REQUIRED_WHAT = {
    name: "a non-empty string made of lowercase letters, digits and '-'",
    robots: 'a list of 1 to 8 robots', boxes: 'a list of 1 to 8 boxes',
    id: "an id made of letters, digits, '_' and '-'", strength: 'an integer >= 0',
    weight: 'an integer >= 1', distance: 'an integer >= 1', robot: 'a robot id', kind: 'partial or crash',
  };
  function intField(obj, key, path, min, what) {
    if (!(key in obj)) return;
    const v = obj[key];
    if (!isInt(v) || v < min) add(lineOf(obj, key), join(path, key), what || `an integer >= ${min}`, describe(v));
  }
  function idField(obj, key, path) {
    if (!(key in obj)) return;
    const v = obj[key];
    if (typeof v !== 'string' || !/^[A-Za-z0-9_-]+$/.test(v)) {
      add(lineOf(obj, key), join(path, key), "an id made of letters, digits, '_' and '-'", describe(v) + (typeof v === 'boolean' ? '' : ''));
    }
  }
  function pairField(obj, key, path, min, allowInt, allowNullHi) {
    if (!(key in obj)) return;
    const v = obj[key];
    const p = join(path, key);
    if (allowInt && isInt(v)) {
      if (v < min) add(lineOf(obj, key), p, `an integer >= ${min} or a list of two integers >= ${min}`, describe(v));
      return;
    }
    if (!Array.isArray(v) || v.length !== 2) {
      add(lineOf(obj, key), p, allowInt ? `an integer >= ${min} or a list of two integers >= ${min}` : `a list of two integers${allowNullHi ? ' (the second may be null)' : ''}`, describe(v));
      return;
    }
    for (let q = 0; q < 2; q++) {
      const x = v[q];
      if (q === 1 && allowNullHi && x === null) continue;
      const m2 = q === 1 && allowNullHi ? 0 : min;
      if (!isInt(x) || x < m2) add(lineOf(v, q), `${p}[${q}]`, `an integer >= ${m2}`, describe(x));
    }
  }
  function paramsBlock(obj, path) {
    if (!isMap(obj)) { add(1, path, 'a mapping of parameters', describe(obj)); return; }
    checkFields(obj, path, PARAM_KEYS, []);
    for (const k of Object.keys(PARAM_DEFAULTS)) {
      intField(obj, k, path, PARAM_MIN[k], k === 'theta' ? 'an integer > 0' : undefined);
    }
    if ('type_weight' in obj) {
      const tw = obj.type_weight;
      const tp = join(path, 'type_weight');
      if (!isMap(tw)) add(lineOf(obj, 'type_weight'), tp, 'a mapping {heavy, fault}', describe(tw));
      else {
        checkFields(tw, tp, ['heavy', 'fault'], []);
        intField(tw, 'heavy', tp, 1);
        intField(tw, 'fault', tp, 1);
      }
    }
  }

  checkFields(top, '', ['name', 'description', 'params', 'robots', 'boxes', 'channel', 'faults', 'simulation'], ['name', 'robots', 'boxes']);
  if ('name' in top && (typeof top.name !== 'string' || !/^[a-z0-9-]+$/.test(top.name))) {
    add(lineOf(top, 'name'), 'name', "a non-empty string made of lowercase letters, digits and '-'",
      describe(top.name) + (typeof top.name === 'boolean' ? ' (YAML reads unquoted true/false/yes/no/on/off as booleans; quote it)' : ''));
  }
  if ('description' in top && typeof top.description !== 'string') add(lineOf(top, 'description'), 'description', 'a string', describe(top.description));
  if ('params' in top) {
    if (!isMap(top.params)) add(lineOf(top, 'params'), 'params', 'a mapping of parameters', describe(top.params));
    else paramsBlock(top.params, 'params');
  }
  const lists = { robots: [], boxes: [], faults: [] };
  for (const key of ['robots', 'boxes', 'faults']) {
    if (!(key in top)) continue;
    const v = top[key];
    if (!Array.isArray(v) || (key !== 'faults' && (v.length < 1 || v.length > 8))) {
      add(lineOf(top, key), key, key === 'faults' ? 'a list of faults' : `a list of 1 to 8 ${key}`, describe(v));
      continue;
    }
    lists[key] = v;
  }
  lists.robots.forEach((r, i) => {
    const p = `robots[${i}]`;
    if (!isMap(r)) { add(lineOf(top.robots, i), p, 'a mapping (a robot)', describe(r)); return; }
    checkFields(r, p, ['id', 'strength', 'speed', 'efficiency', 'params'], ['id', 'strength']);
    idField(r, 'id', p);
    intField(r, 'strength', p, 0);
    intField(r, 'speed', p, 1);
    intField(r, 'efficiency', p, 1);
    if ('params' in r) {
      if (!isMap(r.params)) add(lineOf(r, 'params'), `${p}.params`, 'a mapping of parameters', describe(r.params));
      else paramsBlock(r.params, `${p}.params`);
    }
  });
  lists.boxes.forEach((b, j) => {
    const p = `boxes[${j}]`;
    if (!isMap(b)) { add(lineOf(top.boxes, j), p, 'a mapping (a box)', describe(b)); return; }
    checkFields(b, p, ['id', 'weight', 'distance', 'search', 'priority', 'criticality'], ['id', 'weight', 'distance']);
    idField(b, 'id', p);
    intField(b, 'weight', p, 1);
    intField(b, 'distance', p, 1);
    pairField(b, 'search', p, 1, true, false);
    intField(b, 'priority', p, 0);
    intField(b, 'criticality', p, 1);
  });
  if ('channel' in top) {
    const c = top.channel;
    if (!isMap(c)) add(lineOf(top, 'channel'), 'channel', 'a mapping {delay, loss_budget}', describe(c));
    else {
      checkFields(c, 'channel', ['delay', 'loss_budget'], []);
      pairField(c, 'delay', 'channel', 0, true, false);
      intField(c, 'loss_budget', 'channel', 0);
    }
  }
  lists.faults.forEach((f, k) => {
    const p = `faults[${k}]`;
    if (!isMap(f)) { add(lineOf(top.faults, k), p, 'a mapping (a fault)', describe(f)); return; }
    checkFields(f, p, ['robot', 'kind', 'strength', 'at', 'window'], ['robot', 'kind']);
    idField(f, 'robot', p);
    if ('kind' in f && f.kind !== 'partial' && f.kind !== 'crash') add(lineOf(f, 'kind'), `${p}.kind`, 'partial or crash', describe(f.kind));
    intField(f, 'strength', p, 0);
    intField(f, 'at', p, 1);
    pairField(f, 'window', p, 1, false, true);
    if (f.kind === 'partial' && !('strength' in f)) add(lineOf(top.faults, k), `${p}.strength`, 'an integer >= 0 (required for a partial fault)', describe(undefined), true);
    if (f.kind === 'crash' && 'strength' in f) add(lineOf(f, 'strength'), `${p}.strength`, 'no strength field when kind is crash', describe(f.strength));
    const hasAt = 'at' in f, hasWin = 'window' in f;
    if (hasAt === hasWin) add(lineOf(top.faults, k), p, 'exactly one of at or window', hasAt ? 'both' : 'neither');
  });
  if ('simulation' in top) {
    const s = top.simulation;
    if (!isMap(s)) add(lineOf(top, 'simulation'), 'simulation', 'a mapping {ticks, loss_probability}', describe(s));
    else {
      checkFields(s, 'simulation', ['ticks', 'loss_probability'], []);
      intField(s, 'ticks', 'simulation', 1);
      if ('loss_probability' in s) {
        const v = s.loss_probability;
        const num = isInt(v) ? v : v instanceof YFloat ? v.value : undefined;
        if (num === undefined || Number.isNaN(num) || !(num >= 0 && num <= 1)) {
          add(lineOf(s, 'loss_probability'), 'simulation.loss_probability', 'a number between 0 and 1', describe(v));
        }
      }
    }
  }
  if (problems.length) {
    problems.sort((a, b) => a.line - b.line || (a.missing - b.missing) || (a.path < b.path ? -1 : a.path > b.path ? 1 : 0));
    throw new ScenarioError(problems[0].msg);
  }

  // ---- defaults and merging (section 2.2) ----
  const teamParams = top.params || {};
  function mergeParams(own) {
    const p = { ...PARAM_DEFAULTS, type_weight: { heavy: 1, fault: 2 } };
    for (const src of [teamParams, own || {}]) {
      for (const k of Object.keys(PARAM_DEFAULTS)) if (k in src) p[k] = src[k];
      if (src.type_weight) {
        if ('heavy' in src.type_weight) p.type_weight.heavy = src.type_weight.heavy;
        if ('fault' in src.type_weight) p.type_weight.fault = src.type_weight.fault;
      }
    }
    return p;
  }
  const robots = top.robots.map((r) => {
    const p = mergeParams(r.params);
    return {
      name: r.id, strength: r.strength, speed: r.speed ?? 1, efficiency: r.efficiency ?? 1,
      p: {
        theta: p.theta, delta_fast: p.delta_fast, delta_slow: p.delta_slow, tau: p.tau, phi: p.phi,
        psi: p.psi, lam: p.lambda, broadcast_period: p.broadcast_period, request_period: p.request_period,
        reset_period: p.reset_period, help_interval: p.help_interval, help_value: p.help_value,
        tw: [p.type_weight.heavy, p.type_weight.fault],
        R: Math.max(p.tau, p.help_interval),
        sendCap: Math.max(p.broadcast_period, p.request_period),
      },
      // for error messages: which block set each parameter
      own: r.params || {},
    };
  });
  const boxes = top.boxes.map((b) => {
    const s = b.search === undefined ? [1, 1] : Array.isArray(b.search) ? b.search : [b.search, b.search];
    return { name: b.id, weight: b.weight, distance: b.distance, lo: s[0], hi: s[1], priority: b.priority ?? 0, criticality: b.criticality ?? 1 };
  });
  const ch = top.channel || {};
  const delay = ch.delay === undefined ? [0, 0] : Array.isArray(ch.delay) ? ch.delay : [ch.delay, ch.delay];
  const sim = top.simulation || {};
  const lp = sim.loss_probability === undefined ? 0.1 : sim.loss_probability instanceof YFloat ? sim.loss_probability.value : sim.loss_probability;

  // ---- semantic rules (section 3) ----
  const rl = (i, key) => {
    const r = top.robots[i];
    if (r.params && key in r.params) return { line: lineOf(r.params, key), path: `robots[${i}].params.${key}`, own: true };
    if (top.params && key in top.params) return { line: lineOf(top.params, key), path: `params.${key}`, own: true };
    return { line: lineOf(top, 'params') || 1, path: `params.${key}`, own: false };
  };
  const sem = [];
  const semAdd = (line, path, what, found) => sem.push({ line, path, msg: `${file}:${line}: ${path}: expected ${what}, found ${found}` });
  // 3.1 unique ids
  for (const [key, list] of [['robots', top.robots], ['boxes', top.boxes]]) {
    const seen = {};
    list.forEach((x, i) => {
      if (x.id in seen) {
        semAdd(lineOf(x, 'id'), `${key}[${i}].id`, `a unique ${key === 'robots' ? 'robot' : 'box'} id`, `'${x.id}' again (first at ${key}[${seen[x.id]}].id, line ${lineOf(list[seen[x.id]], 'id')})`);
      } else seen[x.id] = i;
    });
  }
  robots.forEach((r, i) => {
    const p = r.p;
    // 3.2
    const need = Math.max(p.broadcast_period, p.request_period) + delay[1] + 1;
    if (p.tau < need) {
      const w = rl(i, 'tau');
      semAdd(w.line, w.path, `an integer >= ${need} for robot ${r.name} (tau >= max(broadcast_period, request_period) + delay max + 1 = max(${p.broadcast_period}, ${p.request_period}) + ${delay[1]} + 1; otherwise a live teammate would be presumed stopped)`, `${p.tau}${w.own ? '' : ' (the default)'}`);
    }
    // 3.3
    if (p.psi > p.lam) {
      const w = rl(i, 'psi');
      semAdd(w.line, w.path, `an integer <= lambda (${p.lam})`, `${p.psi}${w.own ? '' : ' (the default)'}`);
    }
    // 3.4
    if (p.delta_slow > p.delta_fast) {
      const w = rl(i, 'delta_slow');
      semAdd(w.line, w.path, `an integer <= delta_fast (${p.delta_fast}): Parker assumes the fast rate is faster`, `${p.delta_slow}${w.own ? '' : ' (the default)'}`);
    }
    // 3.5
    if (p.help_interval < p.request_period) {
      const w = rl(i, 'help_interval');
      semAdd(w.line, w.path, `an integer >= request_period (${p.request_period})`, `${p.help_interval}${w.own ? '' : ' (the default)'}`);
    }
  });
  // 3.6 every box can be moved
  const strengths = robots.map(r => r.strength);
  const order = strengths.map((s, i) => i).sort((a, b) => strengths[b] - strengths[a] || a - b);
  const S1 = strengths[order[0]];
  boxes.forEach((b, j) => {
    if (robots.length === 1) {
      if (b.weight > S1) semAdd(lineOf(top.boxes[j], 'weight'), `boxes[${j}].weight`, `a weight <= ${S1}, the strength of ${robots[0].name} (a heavy box needs two robots; the team has one)`, `${b.weight}`);
    } else {
      const S2 = strengths[order[1]];
      if (b.weight > S1 + S2) semAdd(lineOf(top.boxes[j], 'weight'), `boxes[${j}].weight`, `a weight <= ${S1 + S2}, what the two strongest robots push together (${robots[order[0]].name} ${S1} + ${robots[order[1]].name} ${S2}; at most two robots share a box)`, `${b.weight}`);
    }
    // 3.7
    if (b.lo > b.hi) semAdd(lineOf(top.boxes[j], 'search'), `boxes[${j}].search`, 'a range with lo <= hi', `[${b.lo}, ${b.hi}]`);
  });
  if (delay[0] > delay[1]) semAdd(lineOf(ch, 'delay'), 'channel.delay', 'a range with d_min <= d_max', `[${delay[0]}, ${delay[1]}]`);
  // 3.8 faults
  const crashed = {};
  const faults = (top.faults || []).map((f, k) => {
    const ri = top.robots.findIndex(r => r.id === f.robot);
    if (ri < 0) {
      semAdd(lineOf(f, 'robot'), `faults[${k}].robot`, `a robot id (known: ${top.robots.map(r => r.id).join(', ')})`, `unknown robot id '${f.robot}'`);
      return null;
    }
    if (f.kind === 'partial' && f.strength >= robots[ri].strength) {
      semAdd(lineOf(f, 'strength'), `faults[${k}].strength`, `a strength below ${robots[ri].name}'s strength (${robots[ri].strength})`, `${f.strength}`);
    }
    if (f.kind === 'crash') {
      if (ri in crashed) semAdd(lineOf(top.faults, k), `faults[${k}]`, `at most one crash of robot ${robots[ri].name}`, `a second crash (first at faults[${crashed[ri]}])`);
      else crashed[ri] = k;
    }
    let lo, hi, forced;
    if ('at' in f) { lo = f.at; hi = f.at; forced = true; } else { lo = f.window[0]; hi = f.window[1]; forced = false; }
    if (hi !== null && lo > hi) semAdd(lineOf(f, 'window'), `faults[${k}].window`, 'a range with lo <= hi', `[${lo}, ${hi}]`);
    return { robot: ri, kind: f.kind, strength: f.kind === 'partial' ? f.strength : 0, lo, hi, forced };
  });
  if (sem.length) {
    sem.sort((a, b) => a.line - b.line || (a.path < b.path ? -1 : a.path > b.path ? 1 : 0));
    throw new ScenarioError(sem[0].msg);
  }

  // The saturating clock's cap C (model.md 2.3, D24).
  let C = 0;
  for (const f of faults) {
    for (const bnd of [f.lo, f.hi]) if (bnd !== null && bnd + 1 > C) C = bnd + 1;
  }

  return {
    name: top.name, source: file, robots, boxes, faults,
    n: robots.length, m: boxes.length,
    dmin: delay[0], dmax: delay[1], lossBudget: ch.loss_budget ?? 0,
    ticks: sim.ticks ?? 300, lossProbability: lp, C,
  };
}

function similar(a, b) {
  if (a === b) return false;
  // edit distance <= 2
  const d = [];
  for (let x = 0; x <= a.length; x++) { d[x] = [x]; }
  for (let y = 0; y <= b.length; y++) d[0][y] = y;
  for (let x = 1; x <= a.length; x++) {
    for (let y = 1; y <= b.length; y++) {
      d[x][y] = Math.min(d[x - 1][y] + 1, d[x][y - 1] + 1, d[x - 1][y - 1] + (a[x - 1] === b[y - 1] ? 0 : 1));
      if (x > 1 && y > 1 && a[x - 1] === b[y - 2] && a[x - 2] === b[y - 1]) d[x][y] = Math.min(d[x][y], d[x - 2][y - 2] + 1);
    }
  }
  return d[a.length][b.length] <= 2;
}

module.exports = { loadScenario, parseScenario, ScenarioError };
