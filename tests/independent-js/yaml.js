'use strict';
// A small YAML subset parser, written for the scenario files of spec/scenarios/.
//
// Supported: block mappings, block sequences (also "- key: value" items and a sequence
// written at the same indentation as its parent key), flow mappings and flow sequences
// (possibly spread over several lines), single- and double-quoted scalars, plain scalars,
// folded (>) and literal (|) block scalars with the chomping indicators - and +, comments,
// a leading "---" document marker and a UTF-8 byte-order mark.
// Plain scalars are resolved the way PyYAML's YAML 1.1 resolver does (null, booleans
// yes/no/on/off/true/false, integers, floats, dates), so that the scenario checks can tell
// "2" from "2.0" from "'2'" from "yes".
//
// Refused with a YAMLError: anchors, aliases, tags, merge keys, complex keys, directives,
// several documents, multi-line plain scalars, tabs in indentation, duplicate keys.

class YAMLError extends Error {
  constructor(line, msg, kind) {
    super(msg);
    this.line = line;
    this.kind = kind || 'YAML syntax error';
  }
}

// Floats are wrapped, so that a float with an integral value (2.0) is not taken for an integer.
class YFloat {
  constructor(value, text) { this.value = value; this.text = text; }
}
// Dates (YAML 1.1 timestamps) are kept as text, marked.
class YDate {
  constructor(text) { this.text = text; }
}

// Where each node came from: node -> {line, keys: {key: line}, items: [line]}.
const LINES = new WeakMap();

function resolvePlain(text) {
  if (text === '' || text === '~' || /^(null|Null|NULL)$/.test(text)) return null;
  if (/^(yes|Yes|YES|true|True|TRUE|on|On|ON)$/.test(text)) return true;
  if (/^(no|No|NO|false|False|FALSE|off|Off|OFF)$/.test(text)) return false;
  let mm;
  if ((mm = /^([-+]?)0b([01_]+)$/.exec(text))) return signed(mm[1], parseInt(mm[2].replace(/_/g, ''), 2), text);
  if ((mm = /^([-+]?)0x([0-9a-fA-F_]+)$/.exec(text))) return signed(mm[1], parseInt(mm[2].replace(/_/g, ''), 16), text);
  if ((mm = /^([-+]?)0([0-7_]+)$/.exec(text))) return signed(mm[1], parseInt(mm[2].replace(/_/g, ''), 8), text);
  if ((mm = /^([-+]?)(0|[1-9][0-9_]*)$/.exec(text))) return signed(mm[1], parseInt(mm[2].replace(/_/g, ''), 10), text);
  if (/^[-+]?[1-9][0-9_]*(:[0-5]?[0-9])+$/.test(text)) {
    throw new YAMLError(null, `sexagesimal number ${text} is not supported`, 'YAML error');
  }
  if (/^[-+]?([0-9][0-9_]*)\.[0-9_]*([eE][-+][0-9]+)?$/.test(text) || /^[-+]?\.[0-9_]+([eE][-+][0-9]+)?$/.test(text)) {
    return new YFloat(parseFloat(text.replace(/_/g, '')), text);
  }
  if (/^[-+]?\.(inf|Inf|INF)$/.test(text)) return new YFloat(text[0] === '-' ? -Infinity : Infinity, text);
  if (/^\.(nan|NaN|NAN)$/.test(text)) return new YFloat(NaN, text);
  if (/^[0-9][0-9][0-9][0-9]-[0-9][0-9]?-[0-9][0-9]?([Tt ].*)?$/.test(text)) return new YDate(text);
  return text;
}

function signed(sign, v, text) {
  if (!Number.isSafeInteger(v)) throw new YAMLError(null, `integer ${text} is too large`, 'YAML error');
  return sign === '-' ? -v : v;
}

function parse(text) {
  if (text.charCodeAt(0) === 0xfeff) text = text.slice(1);
  const raw = text.split(/\r\n|\n|\r/);
  const lines = raw.map((r, idx) => lineObject(r, idx + 1));
  let pos = 0;

  function lineObject(r, no) {
    let ind = 0;
    while (ind < r.length && r[ind] === ' ') ind++;
    if (r[ind] === '\t') {
      // a tab in indentation; harmless only if the rest is blank or a comment
      const rest = r.slice(ind).replace(/^[ \t]+/, '');
      if (rest !== '' && rest[0] !== '#') throw new YAMLError(no, 'found a tab character that violates indentation');
    }
    const content = stripComment(r.slice(ind), no).replace(/[ \t]+$/, '');
    return { no, raw: r, indent: ind, content };
  }

  function stripComment(s, no) {
    let q = null;
    for (let k = 0; k < s.length; k++) {
      const c = s[k];
      if (q) {
        if (q === '"' && c === '\\') { k++; continue; }
        if (c === q) {
          if (q === "'" && s[k + 1] === "'") { k++; continue; }
          q = null;
        }
        continue;
      }
      if ((c === '"' || c === "'") && (k === 0 || /[\s\[\]{},:]/.test(s[k - 1]) || /^-\s*$/.test(s.slice(0, k)))) { q = c; continue; }
      if (c === '#' && (k === 0 || s[k - 1] === ' ' || s[k - 1] === '\t')) return s.slice(0, k);
    }
    return s;
  }

  function skipBlank() {
    while (pos < lines.length && lines[pos].content === '') pos++;
  }

  // Leading directives / document markers.
  skipBlank();
  if (pos < lines.length && lines[pos].content.startsWith('%')) {
    throw new YAMLError(lines[pos].no, 'directives are not supported', 'YAML error');
  }
  if (pos < lines.length && lines[pos].indent === 0 && /^---(\s|$)/.test(lines[pos].content)) {
    const rest = lines[pos].content.slice(3).trim();
    if (rest !== '') throw new YAMLError(lines[pos].no, 'content after "---" is not supported', 'YAML error');
    pos++;
  }
  skipBlank();
  if (pos >= lines.length) return { value: undefined, empty: true };
  const firstLine = lines[pos].no;
  const value = parseNode(-1);
  skipBlank();
  if (pos < lines.length) {
    const l = lines[pos];
    if (/^(---|\.\.\.)(\s|$)/.test(l.content) && l.indent === 0) {
      if (l.content.startsWith('---')) throw new YAMLError(l.no, 'several documents in one file are not supported', 'YAML error');
      pos++;
      skipBlank();
      if (pos >= lines.length) return { value, empty: false, line: firstLine };
    }
    throw new YAMLError(lines[pos].no, 'expected <block end>, but found more content (bad indentation?)');
  }
  return { value, empty: false, line: firstLine };

  // A node whose first line has indentation > parentIndent.
  function parseNode(parentIndent) {
    skipBlank();
    if (pos >= lines.length) return null;
    const l = lines[pos];
    if (l.indent <= parentIndent) return null;
    if (isSeqItem(l.content)) return parseSeq(l.indent);
    if (findMapColon(l.content, l.no) >= 0) return parseMap(l.indent);
    // a lone scalar or flow node
    const v = parseInlineValue(l.content, l.indent, parentIndent, l.no);
    return v;
  }

  function isSeqItem(c) { return c === '-' || c.startsWith('- ') || c.startsWith('-\t'); }

  function checkUnsupported(c, no) {
    if (c.startsWith('&')) throw new YAMLError(no, 'anchors (&) are not supported', 'YAML error');
    if (c.startsWith('*')) throw new YAMLError(no, 'aliases (*) are not supported', 'YAML error');
    if (c.startsWith('!')) throw new YAMLError(no, `tags are not supported (found ${c.split(/\s/)[0]})`, 'YAML error');
    if (c.startsWith('?')) throw new YAMLError(no, 'complex keys (?) are not supported', 'YAML error');
    if (c.startsWith('@') || c.startsWith('`')) throw new YAMLError(no, `found character ${c[0]} that cannot start any token`);
  }

  // Index of the ':' that separates a block mapping key from its value, or -1.
  function findMapColon(c, no) {
    if (c.startsWith('{') || c.startsWith('[')) return -1;
    let k = 0;
    if (c[0] === '"' || c[0] === "'") {
      k = endOfQuoted(c, 0, no);
      let e = k;
      while (e < c.length && c[e] === ' ') e++;
      if (c[e] === ':' && (e + 1 === c.length || c[e + 1] === ' ' || c[e + 1] === '\t')) return e;
      return -1;
    }
    for (; k < c.length; k++) {
      if (c[k] === ':' && (k + 1 === c.length || c[k + 1] === ' ' || c[k + 1] === '\t')) return k;
    }
    return -1;
  }

  function endOfQuoted(c, start, no) {
    const q = c[start];
    for (let k = start + 1; k < c.length; k++) {
      if (q === '"' && c[k] === '\\') { k++; continue; }
      if (c[k] === q) {
        if (q === "'" && c[k + 1] === "'") { k++; continue; }
        return k + 1;
      }
    }
    throw new YAMLError(no, 'while scanning a quoted scalar, found unexpected end of line (multi-line quoted scalars are not supported)');
  }

  function unquote(s, no) {
    if (s[0] === "'") return s.slice(1, -1).replace(/''/g, "'");
    let out = '';
    for (let k = 1; k < s.length - 1; k++) {
      const c = s[k];
      if (c !== '\\') { out += c; continue; }
      const e = s[++k];
      const map = { n: '\n', t: '\t', r: '\r', '0': '\0', '"': '"', '\\': '\\', '/': '/', ' ': ' ', a: '\x07', b: '\b', e: '\x1b', f: '\f', v: '\v' };
      if (e in map) out += map[e];
      else if (e === 'x' || e === 'u' || e === 'U') {
        const len = e === 'x' ? 2 : e === 'u' ? 4 : 8;
        const hex = s.slice(k + 1, k + 1 + len);
        if (!/^[0-9a-fA-F]+$/.test(hex) || hex.length !== len) throw new YAMLError(no, 'bad escape in a double-quoted scalar');
        out += String.fromCodePoint(parseInt(hex, 16));
        k += len;
      } else throw new YAMLError(no, `found unknown escape character ${JSON.stringify(e)}`);
    }
    return out;
  }

  function parseKey(c, colon, no) {
    const kt = c.slice(0, colon).replace(/[ \t]+$/, '');
    if (kt === '') throw new YAMLError(no, 'empty keys are not supported', 'YAML error');
    if (kt === '<<') throw new YAMLError(no, 'merge keys (<<) are not supported', 'YAML error');
    checkUnsupported(kt, no);
    if (kt[0] === '"' || kt[0] === "'") return unquote(kt, no);
    if (kt.startsWith('[') || kt.startsWith('{')) throw new YAMLError(no, 'flow collections as keys are not supported', 'YAML error');
    const v = resolvePlain(kt);
    if (typeof v !== 'string') {
      throw new YAMLError(no, `keys must be text, found ${kt}`, 'YAML error');
    }
    return v;
  }

  function parseMap(ind) {
    const obj = {};
    const info = { line: lines[pos].no, keys: {}, items: null };
    LINES.set(obj, info);
    for (;;) {
      skipBlank();
      if (pos >= lines.length) break;
      const l = lines[pos];
      if (l.indent < ind) break;
      if (l.indent > ind) throw new YAMLError(l.no, 'mapping values are not allowed here (bad indentation)');
      if (/^(---|\.\.\.)(\s|$)/.test(l.content) && l.indent === 0) break;
      if (isSeqItem(l.content)) throw new YAMLError(l.no, 'expected <block end>, but found \'-\' (a list item inside a mapping)');
      const colon = findMapColon(l.content, l.no);
      if (colon < 0) throw new YAMLError(l.no, 'could not find expected \':\' (a mapping key without a value)');
      const key = parseKey(l.content, colon, l.no);
      if (Object.prototype.hasOwnProperty.call(obj, key)) {
        throw new YAMLError(l.no, `found duplicate key ${JSON.stringify(key)} (first on line ${info.keys[key]})`, 'YAML error');
      }
      const rest = l.content.slice(colon + 1).replace(/^[ \t]+/, '');
      info.keys[key] = l.no;
      pos++;
      let v;
      if (rest === '') {
        skipBlank();
        if (pos < lines.length && lines[pos].indent > ind) v = parseNode(ind);
        else if (pos < lines.length && lines[pos].indent === ind && isSeqItem(lines[pos].content)) v = parseSeq(ind);
        else v = null;
      } else {
        pos--;
        v = parseInlineValue(rest, ind, ind, l.no, true);
      }
      obj[key] = v;
    }
    return obj;
  }

  function parseSeq(ind) {
    const arr = [];
    const info = { line: lines[pos].no, keys: null, items: [] };
    LINES.set(arr, info);
    for (;;) {
      skipBlank();
      if (pos >= lines.length) break;
      const l = lines[pos];
      if (l.indent < ind) break;
      if (l.indent > ind) throw new YAMLError(l.no, 'expected <block end>, but found a more indented line');
      if (!isSeqItem(l.content)) break;
      info.items.push(l.no);
      let off = 1;
      while (off < l.content.length && (l.content[off] === ' ' || l.content[off] === '\t')) off++;
      const rest = l.content.slice(off);
      if (rest === '') {
        pos++;
        arr.push(parseNode(ind));
        continue;
      }
      const col = ind + off;
      if (isSeqItem(rest) || findMapColon(rest, l.no) >= 0) {
        // the item is a block collection starting on this line: re-read the line at its column
        lines[pos] = { no: l.no, raw: l.raw, indent: col, content: rest };
        arr.push(isSeqItem(rest) ? parseSeq(col) : parseMap(col));
        continue;
      }
      arr.push(parseInlineValue(rest, ind, ind, l.no, true));
    }
    return arr;
  }

  // A value written on the current line (pos). ownerIndent: the indentation of the key or item
  // that owns it; continuation lines of flow collections and block scalars must be deeper.
  function parseInlineValue(c, ownerIndent, parentIndent, no) {
    checkUnsupported(c, no);
    if (c[0] === '>' || c[0] === '|') {
      pos++;
      return blockScalar(c, ownerIndent, no);
    }
    if (c[0] === '{' || c[0] === '[') {
      // gather lines until the brackets balance
      let textAll = c;
      let start = pos;
      pos++;
      for (;;) {
        const r = tryFlow(textAll, no);
        if (r.ok) {
          if (r.rest.trim() !== '') throw new YAMLError(no, `expected the end of the line after a flow collection, found ${JSON.stringify(r.rest.trim())}`);
          return r.value;
        }
        if (r.error) throw r.error;
        skipBlank();
        if (pos >= lines.length || lines[pos].indent <= parentIndent) {
          throw new YAMLError(lines[start].no, 'while parsing a flow collection, expected \',\' or a closing bracket, but the document ended');
        }
        textAll += ' ' + lines[pos].content;
        pos++;
      }
    }
    let v;
    if (c[0] === '"' || c[0] === "'") {
      const e = endOfQuoted(c, 0, no);
      if (c.slice(e).trim() !== '') throw new YAMLError(no, `expected the end of the line after a quoted scalar, found ${JSON.stringify(c.slice(e).trim())}`);
      v = unquote(c.slice(0, e), no);
    } else {
      if (/:\s/.test(c) || c.endsWith(':')) throw new YAMLError(no, 'mapping values are not allowed here');
      try { v = resolvePlain(c); } catch (e) { if (e instanceof YAMLError && e.line == null) e.line = no; throw e; }
    }
    pos++;
    const save = pos;
    skipBlank();
    if (pos < lines.length && lines[pos].indent > parentIndent && !(isSeqItem(lines[pos].content) && lines[pos].indent === parentIndent)) {
      throw new YAMLError(lines[pos].no, 'a continuation line of a plain or quoted scalar (multi-line scalars are not supported), or bad indentation');
    }
    pos = save;
    return v;
  }

  function blockScalar(header, ownerIndent, no) {
    const mm = /^([>|])([-+]?)([1-9]?)([-+]?)$/.exec(header);
    if (!mm) throw new YAMLError(no, `bad block scalar header ${JSON.stringify(header)}`);
    const folded = mm[1] === '>';
    const chomp = mm[2] || mm[4] || '';
    let indent = mm[3] ? ownerIndent + parseInt(mm[3], 10) : -1;
    const body = [];
    while (pos < lines.length) {
      const r = lines[pos].raw;
      if (r.trim() === '') { body.push(''); pos++; continue; }
      let ind = 0;
      while (ind < r.length && r[ind] === ' ') ind++;
      if (indent < 0) {
        if (ind <= ownerIndent) break;
        indent = ind;
      }
      if (ind < indent) break;
      body.push(r.slice(indent));
      pos++;
    }
    // trailing blank lines
    let end = body.length;
    while (end > 0 && body[end - 1] === '') end--;
    const content = body.slice(0, end);
    const trailing = body.length - end;
    let out = '';
    if (folded) {
      for (let k = 0; k < content.length; k++) {
        const ln = content[k];
        if (k === 0) { out = ln; continue; }
        const prev = content[k - 1];
        if (ln === '') out += '\n';
        else if (prev === '' || /^\s/.test(ln) || /^\s/.test(prev)) out += (prev === '' ? '' : '\n') + ln;
        else out += ' ' + ln;
      }
    } else out = content.join('\n');
    if (content.length === 0) return chomp === '+' ? '\n'.repeat(trailing) : '';
    if (chomp === '-') return out;
    if (chomp === '+') return out + '\n' + '\n'.repeat(trailing);
    return out + '\n';
  }

  // Flow collections: returns {ok, value, rest} or {ok: false} if the text ends too soon.
  function tryFlow(s, no) {
    let k = 0;
    class Incomplete {}
    function ws() { while (k < s.length && (s[k] === ' ' || s[k] === '\t')) k++; }
    function node(inMap) {
      ws();
      if (k >= s.length) throw new Incomplete();
      const c = s[k];
      if (c === '{') return flowMap();
      if (c === '[') return flowSeq();
      if (c === '"' || c === "'") {
        const st = k;
        let e;
        try { e = endOfQuoted(s, k, no); } catch (err) { throw new Incomplete(); }
        k = e;
        return unquote(s.slice(st, e), no);
      }
      checkUnsupported(s.slice(k), no);
      const st = k;
      while (k < s.length) {
        const ch = s[k];
        if (ch === ',' || ch === ']' || ch === '}' || ch === '[' || ch === '{') break;
        if (ch === ':' && (k + 1 >= s.length || /[\s,\]}]/.test(s[k + 1]))) break;
        if (ch === '#' && k > st && /\s/.test(s[k - 1])) break;
        k++;
      }
      const t = s.slice(st, k).trim();
      try { return resolvePlain(t); } catch (e) { if (e instanceof YAMLError && e.line == null) e.line = no; throw e; }
    }
    function flowSeq() {
      const arr = [];
      LINES.set(arr, { line: no, keys: null, items: [] });
      k++;
      for (;;) {
        ws();
        if (k >= s.length) throw new Incomplete();
        if (s[k] === ']') { k++; return arr; }
        const v = node(false);
        ws();
        if (k < s.length && s[k] === ':') throw new YAMLError(no, 'single-pair mappings inside flow sequences are not supported', 'YAML error');
        arr.push(v);
        LINES.get(arr).items.push(no);
        ws();
        if (k >= s.length) throw new Incomplete();
        if (s[k] === ',') { k++; continue; }
        if (s[k] === ']') { k++; return arr; }
        throw new YAMLError(no, `while parsing a flow sequence, expected ',' or ']', but found ${JSON.stringify(s[k])}`);
      }
    }
    function flowMap() {
      const obj = {};
      const info = { line: no, keys: {}, items: null };
      LINES.set(obj, info);
      k++;
      for (;;) {
        ws();
        if (k >= s.length) throw new Incomplete();
        if (s[k] === '}') { k++; return obj; }
        if (s[k] === '?') throw new YAMLError(no, 'complex keys (?) are not supported', 'YAML error');
        const keyStart = k;
        const key = node(true);
        if (typeof key !== 'string') {
          if (key !== null && typeof key === 'object') throw new YAMLError(no, 'flow collections as keys are not supported', 'YAML error');
          throw new YAMLError(no, `keys must be text, found ${s.slice(keyStart, k).trim()}`, 'YAML error');
        }
        if (key === '<<') throw new YAMLError(no, 'merge keys (<<) are not supported', 'YAML error');
        ws();
        if (k >= s.length) throw new Incomplete();
        let v = null;
        if (s[k] === ':') {
          k++;
          ws();
          if (k >= s.length) throw new Incomplete();
          if (s[k] === ',' || s[k] === '}') v = null;
          else v = node(false);
        }
        if (Object.prototype.hasOwnProperty.call(obj, key)) {
          throw new YAMLError(no, `found duplicate key ${JSON.stringify(key)}`, 'YAML error');
        }
        obj[key] = v;
        info.keys[key] = no;
        ws();
        if (k >= s.length) throw new Incomplete();
        if (s[k] === ',') { k++; continue; }
        if (s[k] === '}') { k++; return obj; }
        throw new YAMLError(no, `while parsing a flow mapping, expected ',' or '}', but found ${JSON.stringify(s[k])}`);
      }
    }
    try {
      const v = node(false);
      return { ok: true, value: v, rest: s.slice(k) };
    } catch (e) {
      if (e instanceof Incomplete) return { ok: false };
      if (e instanceof YAMLError) return { ok: false, error: e };
      throw e;
    }
  }
}

module.exports = { parse, YAMLError, YFloat, YDate, LINES };
