// fpulive_parts.js -- chapter 10's parts tool in the page: fpulib.studies.parts.read_parts, the input checks of
// plan_parts (_counts, _relative) and the placements of fpulib.studies.placement (sorted_placement,
// centrosymmetric_pairing, placement_score) in JavaScript, with the same values bit for bit and the same error
// messages for the same bad input (tests/test_live_parts.py runs both on one table).  Used by the page
// (_static/fpulive_parts.js, which loads this file from fpulive/) and by Node (require) in the tests.
//
// The limits (MAX_PARTS, MAX_FILE_BYTES, MAX_PERCENT) are not written here: the caller passes fpulib's (the
// page reads them from the panel's data attributes, fpulib.viz.live_parts; the tests from fpulib).
(function (root) {
  "use strict";

  class PartsError extends Error {
    constructor(message, type) { super(message); this.name = type || "ValueError"; }
  }
  const fail = (message) => { throw new PartsError(message); };

  // ---------------------------------------------------------------- Python's str methods and formats
  // str.isspace: the characters CPython calls whitespace (bidirectional WS, B, S or category Zs).
  const SPACE = new Set([..."\t\n\x0b\x0c\r\x1c\x1d\x1e\x1f \x85\xa0\u1680\u2000\u2001\u2002\u2003\u2004\u2005" +
    "\u2006\u2007\u2008\u2009\u200a\u2028\u2029\u202f\u205f\u3000"]);
  function strip(s) {
    const cs = [...s];
    let a = 0, b = cs.length;
    while (a < b && SPACE.has(cs[a])) a++;
    while (b > a && SPACE.has(cs[b - 1])) b--;
    return cs.slice(a, b).join("");
  }
  // str.splitlines: \n, \r, \r\n, \v, \f, \x1c, \x1d, \x1e, \x85, \u2028, \u2029 end a line.
  const BREAKS = new Set([..."\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029"]);
  function splitlines(s) {
    const out = [];
    let start = 0, i = 0;
    while (i < s.length) {
      if (BREAKS.has(s[i])) {
        out.push(s.slice(start, i));
        i += s[i] === "\r" && s[i + 1] === "\n" ? 2 : 1;
        start = i;
      } else i++;
    }
    if (start < s.length) out.push(s.slice(start));
    return out;
  }
  // str.isdigit: decimal digits and the other characters of Numeric_Type=Digit (superscripts, circled ...).
  const DIGIT = /^(?:\p{Nd}|[\u00b2\u00b3\u00b9\u1369-\u1371\u19da\u2070\u2074-\u2079\u2080-\u2089\u2460-\u2468\u2474-\u247c\u2488-\u2490\u24ea\u24f5-\u24fd\u24ff\u2776-\u277e\u2780-\u2788\u278a-\u2792\u{10a40}-\u{10a43}\u{10e60}-\u{10e68}\u{11052}-\u{1105a}\u{1f100}-\u{1f10a}])+$/u;
  const isdigit = (s) => DIGIT.test(s);

  // repr(str): CPython's quotes and escapes (str.isprintable: not Cc, Cf, Cs, Co, Cn, Zl, Zp, Zs but ' ').
  const UNPRINTABLE = /[\p{Cc}\p{Cf}\p{Cs}\p{Co}\p{Cn}\p{Zl}\p{Zp}\p{Zs}]/u;
  function repr(s) {
    const q = s.includes("'") && !s.includes('"') ? '"' : "'";
    let out = q;
    for (const c of s) {
      const cp = c.codePointAt(0);
      if (c === q || c === "\\") out += "\\" + c;
      else if (c === "\t") out += "\\t";
      else if (c === "\n") out += "\\n";
      else if (c === "\r") out += "\\r";
      else if (c !== " " && UNPRINTABLE.test(c)) {
        if (cp < 0x100) out += "\\x" + cp.toString(16).padStart(2, "0");
        else if (cp < 0x10000) out += "\\u" + cp.toString(16).padStart(4, "0");
        else out += "\\U" + cp.toString(16).padStart(8, "0");
      } else out += c;
    }
    return out + q;
  }

  // The exact decimal digits of a finite double x > 0 rounded half-even to p significant digits: {digits, exp}
  // with x ~ 0.d1d2...dp * 10^(exp+1), i.e. d1 is the digit of 10^exp.  (Python's float formatting is exact.)
  function roundedDigits(x, p) {
    const buf = new DataView(new ArrayBuffer(8));
    buf.setFloat64(0, x);
    const bits = buf.getBigUint64(0);
    const be = Number((bits >> 52n) & 0x7ffn);
    let mant = bits & ((1n << 52n) - 1n);
    let e2;
    if (be === 0) e2 = -1074; else { mant |= 1n << 52n; e2 = be - 1075; }
    let num = mant, den = 1n; // x = num / den exactly
    if (e2 >= 0) num <<= BigInt(e2); else den <<= BigInt(-e2);
    let exp = num.toString().length - den.toString().length; // estimate of floor(log10 x)
    const pow = (k) => 10n ** BigInt(k);
    const ge = (k) => (k >= 0 ? num >= den * pow(k) : num * pow(-k) >= den); // x >= 10^k
    while (!ge(exp)) exp--;
    while (ge(exp + 1)) exp++;
    // scaled = x * 10^(p-1-exp), in [10^(p-1), 10^p)
    const sh = p - 1 - exp;
    let n = sh >= 0 ? num * pow(sh) : num, d = sh >= 0 ? den : den * pow(-sh);
    let q = n / d;
    const r2 = 2n * (n - q * d);
    if (r2 > d || (r2 === d && q % 2n === 1n)) q += 1n;
    if (q === pow(p)) { q = pow(p - 1); exp += 1; }
    return { digits: q.toString(), exp };
  }

  function expo(e) { return (e < 0 ? "-" : "+") + String(Math.abs(e)).padStart(2, "0"); }

  // format(x, ".{p}g")
  function formatG(x, p) {
    if (Number.isNaN(x)) return "nan";
    if (!Number.isFinite(x)) return x > 0 ? "inf" : "-inf";
    const sign = x < 0 || Object.is(x, -0) ? "-" : "";
    x = Math.abs(x);
    if (x === 0) return sign + "0";
    const { digits, exp } = roundedDigits(x, p);
    let s;
    if (exp >= -4 && exp < p) {
      if (exp >= 0) s = digits.slice(0, exp + 1).padEnd(exp + 1, "0") + "." + digits.slice(exp + 1);
      else s = "0." + "0".repeat(-exp - 1) + digits;
      if (s.includes(".")) s = s.replace(/0+$/, "").replace(/\.$/, "");
      return sign + s;
    }
    let m = digits[0] + "." + digits.slice(1);
    m = m.replace(/0+$/, "").replace(/\.$/, "");
    return sign + m + "e" + expo(exp);
  }

  // repr(float) (and str(np.float64)): the shortest digits that round-trip, exponent form below 1e-4 and from 1e16.
  function reprFloat(x) {
    if (Number.isNaN(x)) return "nan";
    if (!Number.isFinite(x)) return x > 0 ? "inf" : "-inf";
    if (x === 0) return Object.is(x, -0) ? "-0.0" : "0.0";
    const sign = x < 0 ? "-" : "";
    const [mant, e] = Math.abs(x).toExponential().split("e");
    const digits = mant.replace(".", ""), exp = Number(e);
    if (exp >= -4 && exp < 16) {
      let s;
      if (exp >= 0) {
        s = digits.slice(0, exp + 1).padEnd(exp + 1, "0");
        const frac = digits.slice(exp + 1);
        s += "." + (frac || "0");
      } else s = "0." + "0".repeat(-exp - 1) + digits;
      return sign + s;
    }
    return sign + digits[0] + (digits.length > 1 ? "." + digits.slice(1) : "") + "e" + expo(exp);
  }

  // ---------------------------------------------------------------- UTF-8 as CPython decodes it
  const cont = (b) => b >= 0x80 && b < 0xc0;
  // null, or {start, reason} of the first error of bytes.decode("utf-8") (CPython's decoder)
  function utf8Error(b) {
    const end = b.length;
    let i = 0;
    while (i < end) {
      const c = b[i];
      if (c < 0x80) { i++; continue; }
      const bad = (reason) => ({ start: i, reason });
      if (c < 0xc2 || c > 0xf4) return bad("invalid start byte");
      const left = end - i;
      if (c < 0xe0) {
        if (left < 2) return bad("unexpected end of data");
        if (!cont(b[i + 1])) return bad("invalid continuation byte");
        i += 2;
      } else if (c < 0xf0) {
        if (left < 3) {
          if (left < 2) return bad("unexpected end of data");
          const c2 = b[i + 1];
          if (!cont(c2) || (c2 < 0xa0 ? c === 0xe0 : c === 0xed)) return bad("invalid continuation byte");
          return bad("unexpected end of data");
        }
        const c2 = b[i + 1];
        if (!cont(c2) || (c === 0xe0 && c2 < 0xa0) || (c === 0xed && c2 >= 0xa0)) return bad("invalid continuation byte");
        if (!cont(b[i + 2])) return bad("invalid continuation byte");
        i += 3;
      } else {
        if (left < 4) {
          if (left < 2) return bad("unexpected end of data");
          const c2 = b[i + 1];
          if (!cont(c2) || (c2 < 0x90 ? c === 0xf0 : c === 0xf4)) return bad("invalid continuation byte");
          if (left < 3) return bad("unexpected end of data");
          if (!cont(b[i + 2])) return bad("invalid continuation byte");
          return bad("unexpected end of data");
        }
        const c2 = b[i + 1];
        if (!cont(c2) || (c === 0xf0 && c2 < 0x90) || (c === 0xf4 && c2 >= 0x90)) return bad("invalid continuation byte");
        if (!cont(b[i + 2]) || !cont(b[i + 3])) return bad("invalid continuation byte");
        i += 4;
      }
    }
    return null;
  }

  function decode(raw, where) {
    if ((raw[0] === 0xff && raw[1] === 0xfe) || (raw[0] === 0xfe && raw[1] === 0xff)) {
      fail(`${where} is not UTF-8 text but UTF-16 (Excel's 'Unicode text'); save it as 'CSV UTF-8'`);
    }
    const bom = raw.length >= 3 && raw[0] === 0xef && raw[1] === 0xbb && raw[2] === 0xbf ? 3 : 0;
    const body = raw.subarray(bom);
    const err = utf8Error(body);
    if (err) {
      const at = bom + err.start;
      let line = 1;
      for (let j = 0; j < at; j++) if (raw[j] === 0x0a) line++;
      fail(`${where} is not UTF-8 text (${err.reason} at byte ${at}, line ${line}: 0x${raw[at].toString(16).padStart(2, "0")}); ` +
        "save it as UTF-8 ('CSV UTF-8')");
    }
    return new TextDecoder("utf-8", { ignoreBOM: true }).decode(body); // utf-8-sig strips one BOM, no more
  }

  // ---------------------------------------------------------------- read_parts
  const DECIMAL_COMMA = /^[-+]?[0-9]*,[0-9]+(?:[eE][-+]?[0-9]+)?$|^[-+]?[0-9]+,(?:[eE][-+]?[0-9]+)?$/;
  const NUMBER = /^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$|^[-+]?(?:inf|infinity|nan)$/i;
  const SEP_LINE = /^sep=(?:[,;]|\t|\\t)$/;
  const THOUSANDS = /^[-+]?[0-9]{1,3}(?:,[0-9]{3})+(?:\.[0-9]*)?(?:[eE][-+]?[0-9]+)?$/;

  // float(field) of a field NUMBER matches (nan and inf included), or null
  function number(field) {
    if (!NUMBER.test(field)) return null;
    const m = /^([-+]?)(inf|infinity|nan)$/i.exec(field);
    if (m) return m[2].toLowerCase() === "nan" ? NaN : m[1] === "-" ? -Infinity : Infinity;
    return Number(field);
  }

  function uncommented(line) {
    let quoted = false;
    for (let i = 0; i < line.length; i++) {
      const c = line[i];
      if (c === '"') quoted = !quoted;
      else if (!quoted && (c === "#" || line.startsWith("//", i))) return line.slice(0, i);
    }
    return line;
  }

  const unquoted = (body) => body.replace(/"(?:[^"]|"")*"/g, "");

  function split(body, sep, where, ln) {
    const out = [], n = body.length;
    let i = 0;
    for (;;) {
      while (i < n && (body[i] === " " || body[i] === "\t") && body[i] !== sep) i++;
      if (i < n && body[i] === '"') {
        let j = i + 1, text = "";
        for (;;) {
          if (j >= n) fail(`${where} line ${ln}: a double quote is not closed; close it or remove it`);
          if (body[j] === '"') {
            if (j + 1 < n && body[j + 1] === '"') { text += '"'; j += 2; continue; }
            break;
          }
          text += body[j];
          j++;
        }
        i = j + 1;
        while (i < n && (body[i] === " " || body[i] === "\t") && body[i] !== sep) i++;
        if (i < n && body[i] !== sep) {
          fail(`${where} line ${ln}: text after a closing double quote (${repr(strip(body.slice(i)))}); ` +
            `separate the fields with ${repr(sep)}`);
        }
        out.push([strip(text), true]);
      } else {
        let j = body.indexOf(sep, i);
        j = j < 0 ? n : j;
        out.push([strip(body.slice(i, j)), false]);
        i = j;
      }
      if (i >= n) return out;
      i += 1; // the separator
      if (i >= n) { out.push(["", false]); return out; }
    }
  }

  function commaNumber(f, quoted, sep, at) {
    const thousands = quoted && THOUSANDS.test(f);
    const decimal = DECIMAL_COMMA.test(f);
    if (thousands && decimal) {
      fail(`${at}: ${repr(f)} is ambiguous (a decimal comma, or a thousands separator?); write it with a '.' (1.020 or 1020)`);
    }
    if (thousands) return f.replaceAll(",", "");
    if (decimal) return f.replaceAll(",", ".");
    if (number(f.replaceAll(",", "")) !== null || f.includes(".")) {
      fail(`${at}: ${repr(f)} mixes separators (the file separates fields with ${repr(sep)}; a ',' may only be a ` +
        "decimal comma" + (quoted ? ", or thousands separators in a quoted field" : "") + ")");
    }
    return f;
  }

  function ambiguous(tokens) {
    if (tokens.some(([, q]) => q)) return false;
    const bare = tokens.map(([f]) => f);
    if (bare.slice(1).some((f) => /^0[0-9]/.test(f))) return true;
    return bare.length === 2 && bare.every(isdigit);
  }

  // read_parts of a file's bytes: raw (Uint8Array), name ("values" or "bonds"), path (how the file is named in
  // the messages: its path for fpulib, the uploaded file's name or "pasted text" in the page), limits
  // {maxFileBytes}.  A Float64Array, or a PartsError with read_parts' message.
  function readParts(raw, name, path, limits) {
    if (!(raw instanceof Uint8Array)) throw new PartsError(`raw must be a Uint8Array, got ${typeof raw}`, "TypeError");
    const max = limits.maxFileBytes;
    if (raw.length > max) fail(`${name}: file ${repr(path)} has ${raw.length} bytes, more than MAX_FILE_BYTES = ${max}`);
    const where = `${name}: file ${repr(path)}`;
    const text = decode(raw, where);
    const lines = [];
    let declared = null;
    splitlines(text).forEach((line, k) => {
      const lineno = k + 1;
      if (line.includes("\x00")) fail(`${where} line ${lineno} holds a NUL byte: not a text file; save it as 'CSV UTF-8'`);
      if (!lines.length && declared === null && SEP_LINE.test(strip(line))) {
        declared = strip(line).slice(4).replace("\\t", "\t");
        return;
      }
      const body = uncommented(line);
      if (strip(body)) lines.push([lineno, body]);
    });
    let seps;
    if (declared !== null) seps = [declared];
    else seps = [";", "\t"].filter((c) => lines.some(([, b]) => unquoted(b).includes(c)));
    if (seps.length > 1) {
      const both = lines.filter(([, b]) => unquoted(b).includes(";") && unquoted(b).includes("\t")).map(([ln]) => ln);
      const ln = both.length ? both[0] : 0;
      fail(`${where}${ln ? ` line ${ln}` : ""} mixes ';' and tab separators; use one kind`);
    }
    const sep = seps.length ? seps[0] : ",";
    let rows = [];
    const amb = [];
    for (const [ln, body] of lines) {
      let tokens = split(body, sep, where, ln);
      if (tokens.length > 1 && tokens[tokens.length - 1][0] === "" && !tokens[tokens.length - 1][1]) tokens = tokens.slice(0, -1);
      const fields = [];
      tokens.forEach(([f0, quoted], k) => {
        const col = k + 1;
        let f = f0;
        if (f === "" && tokens.length > 1) fail(`${where} line ${ln}: empty field ${col} (two separators in a row); remove it`);
        if (f.includes(",") && (quoted || sep !== ",")) f = commaNumber(f, quoted, sep, `${where} line ${ln}, field ${col}`);
        fields.push(f);
      });
      if (sep === "," && declared === null && tokens.length > 1 && ambiguous(tokens)) amb.push([ln, strip(body), tokens.length]);
      rows.push([ln, fields]);
    }
    if (rows.length && rows[0][1].every((f) => number(f) === null)) rows = rows.slice(1); // header
    if (!rows.length) fail(`${where} holds no values (empty, or only comments and a header)`);
    if (rows.length === 1 && amb.length && amb[0][0] === rows[0][0]) {
      const [ln, t, count] = amb[0];
      fail(`${where} line ${ln}: ${repr(t)} is ambiguous: a decimal comma or ${count} values? Quote decimal-comma ` +
        "values (\"1,01\"), separate fields with ';', or declare the separator with a first line sep=, or sep=;");
    }
    if (rows.length > 1) {
      const wide = rows.filter(([, f]) => f.length !== 1);
      if (wide.length) {
        const [ln, f] = wide[0];
        let hint = "";
        if (sep === "," && f.length === 2 && f.every(isdigit)) {
          hint = `: ${repr(f.join(","))} looks like a decimal comma; save the file with ';' separators ` +
            "(or '.' as the decimal mark)";
        }
        fail(`${where} line ${ln} has ${f.length} fields: a file must be one value per line ` +
          `(a column) or all values on one line (a row)${hint}`);
      }
    }
    const values = [];
    for (const [ln, fields] of rows) {
      fields.forEach((field, k) => {
        const at = `line ${ln}` + (fields.length > 1 ? `, field ${k + 1}` : "");
        const x = number(field);
        if (x === null) fail(`${where} ${at}: ${repr(field)} is not a number`);
        if (!Number.isFinite(x)) fail(`${where} ${at}: ${repr(field)} is not a finite number; give the measured value`);
        values.push(x);
      });
    }
    return Float64Array.from(values);
  }

  // ---------------------------------------------------------------- plan_parts' checks
  // np.add.reduce of a contiguous float64 array: NumPy's pairwise summation (blocks of 128, 8 accumulators).
  function pairwiseSum(a, lo = 0, n = a.length) {
    if (n < 8) {
      let r = 0.0;
      for (let i = 0; i < n; i++) r += a[lo + i];
      return r;
    }
    if (n <= 128) {
      const r = new Float64Array(8);
      for (let j = 0; j < 8; j++) r[j] = a[lo + j];
      let i = 8;
      for (; i < n - (n % 8); i += 8) for (let j = 0; j < 8; j++) r[j] += a[lo + i + j];
      let res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
      for (; i < n; i++) res += a[lo + i];
      return res;
    }
    let n2 = Math.floor(n / 2);
    n2 -= n2 % 8;
    return pairwiseSum(a, lo, n2) + pairwiseSum(a, lo + n2, n - n2);
  }

  const TINY = 2.2250738585072014e-308; // np.finfo(float).tiny: the smallest normal double (IEEE 754, not a setting)

  // parts._relative: {t, scale}
  function relative(name, raw, normalize, limits) {
    if (raw.length === 0) fail(`${name} must hold at least 2 values, got none`);
    let i = raw.findIndex((x) => !Number.isFinite(x));
    if (i >= 0) fail(`${name} must be finite: value ${i} (0-based) is ${reprFloat(raw[i])}`);
    i = raw.findIndex((x) => x <= 0);
    if (i >= 0) fail(`${name} must be > 0 (component values): value ${i} (0-based) is ${reprFloat(raw[i])}`);
    i = raw.findIndex((x) => x < TINY);
    if (i >= 0) {
      fail(`${name} must be normal floating-point numbers (>= ${formatG(TINY, 3)}); value ${i} (0-based) is ` +
        `${formatG(raw[i], 3)}, too small to divide exactly: give the values in a smaller unit`);
    }
    let top = -Infinity;
    for (const x of raw) if (x > top) top = x;
    let scale = 1.0;
    if (normalize) {
      const q = raw.map((x) => x / top);
      scale = top * (pairwiseSum(q) / q.length);
    }
    const t = raw.map((x) => x / scale);
    let dev = -Infinity, at = 0;
    t.forEach((x, k) => { const d = Math.abs(x - 1.0); if (d > dev) { dev = d; at = k; } }); // np.argmax: the first
    const percent = 100.0 * dev;
    if (percent >= limits.maxPercent) {
      fail(`${name} imply a tolerance of ${formatG(percent, 4)} % (value ${at} is ${formatG(t[at], 4)} times ` +
        `${normalize ? "the mean" : "nominal"}): the supported range is 0 <= tolerance < ${formatG(limits.maxPercent, 6)} %`);
    }
    return { t, scale, percent };
  }

  // parts._counts: N from the counts (sites, bonds: arrays or null), checked against n (null: not given).
  function counts(coupling, terms, n, sites, bonds, limits) {
    const need = { sites: null, bonds: null };
    if (coupling === "symmetric" || terms === "both" || terms === "linear") need.sites = 0;
    if (coupling === "asymmetric" && (terms === "both" || terms === "nonlinear")) need.bonds = 1;
    const given = { sites, bonds };
    const label = (key) => (key === "sites" ? "values" : "bonds");
    for (const key of ["sites", "bonds"]) {
      const value = given[key];
      if (need[key] === null && value !== null) {
        const hint = key === "sites" ? " (Eq. 5 nonlinear terms only: pass the N+1 bond values as bonds=, values=None)" : "";
        fail(`${label(key)} must not be given for coupling=${repr(coupling)}, terms=${repr(terms)}${hint}`);
      }
      if (need[key] !== null && value === null) fail(`${label(key)} must be given for coupling=${repr(coupling)}, terms=${repr(terms)}`);
    }
    const implied = [...new Set(["sites", "bonds"].filter((k) => given[k] !== null).map((k) => given[k].length - need[k]))].sort((a, b) => a - b);
    if (implied.length > 1) {
      fail("bonds must have one value more than values (N+1 bonds for N sites, the wall bonds included): " +
        `got ${sites.length} values and ${bonds.length} bonds`);
    }
    const nFrom = implied[0];
    if (n !== null && n !== undefined) {
      if (!Number.isInteger(n)) throw new PartsError(`n must be an integer, got ${n}`, "TypeError"); // check_int
      if (n < 2) fail(`n must be >= 2, got ${n}`);
      if (n > limits.maxParts) fail(`n must be <= ${limits.maxParts}, got ${n}`);
      if (n !== nFrom) {
        const want = ["sites", "bonds"].filter((k) => need[k] !== null).map((k) => `${n + need[k]} ${label(k)}`).join(" and ");
        const got = ["sites", "bonds"].filter((k) => given[k] !== null).map((k) => `${given[k].length} ${label(k)}`).join(" and ");
        fail(`wrong count for N = ${n}: coupling=${repr(coupling)}, terms=${repr(terms)} needs ${want}, got ${got}`);
      }
    }
    if (!(nFrom >= 2 && nFrom <= limits.maxParts)) {
      const what = sites !== null ? "values" : "bonds";
      const count = (sites !== null ? sites : bonds).length;
      fail(`${what}: ${count} values give N = ${nFrom}; N must be 2..${limits.maxParts} (fpulib.studies.parts.MAX_PARTS)`);
    }
    return nFrom;
  }

  // plan_parts up to its first simulation: inputs {values, bonds} (Uint8Array or null) with their file names
  // {valuesPath, bondsPath}, coupling, terms, n (or null), normalize.  {n, sites, bonds, scale, percent}.
  function planInputs(inp, limits) {
    const rawSites = inp.values == null ? null : readParts(inp.values, "values", inp.valuesPath, limits);
    const rawBonds = inp.bonds == null ? null : readParts(inp.bonds, "bonds", inp.bondsPath, limits);
    if (rawSites === null && rawBonds === null) {
      fail("values must be given (the measured parts); for Eq. 5 nonlinear terms only, give bonds=");
    }
    for (const [label, raw] of [["values", rawSites], ["bonds", rawBonds]]) {
      if (raw !== null && raw.length === 0) fail(`${label} must hold at least 2 values, got none`);
    }
    const normalize = inp.normalize === undefined ? true : inp.normalize;
    const n = counts(inp.coupling, inp.terms, inp.n, rawSites, rawBonds, limits);
    const out = { n, sites: null, bonds: null, scale: {}, percent: 0.0 };
    for (const [key, label, raw] of [["sites", "values", rawSites], ["bonds", "bonds", rawBonds]]) {
      if (raw === null) continue;
      const r = relative(label, raw, normalize, limits);
      out[key] = r.t;
      out.scale[key] = r.scale;
      out.percent = Math.max(out.percent, r.percent);
    }
    return out;
  }

  // ---------------------------------------------------------------- placements (fpulib.studies.placement)
  // np.argsort(v, kind="stable")
  function argsort(v) {
    return Array.from(v.keys()).sort((a, b) => (v[a] < v[b] ? -1 : v[a] > v[b] ? 1 : a - b));
  }

  function sortedPlacement(v) {
    const o = argsort(v);
    return Float64Array.from(o, (i) => v[i]);
  }

  function sumSq(a) { return pairwiseSum(a.map((x) => x * x)); }

  // nearest_pairing: {pairs: [[i, j]], leftover: index or null}
  function nearestPairing(v) {
    const order = argsort(v), s = Float64Array.from(order, (i) => v[i]), m = s.length;
    const pairs = [];
    if (m % 2 === 0) {
      for (let p = 0; p < m; p += 2) pairs.push([order[p], order[p + 1]]);
      return { pairs, leftover: null };
    }
    const h = (m - 1) / 2;
    const gapsEven = new Float64Array(h), gapsOdd = new Float64Array(h);
    for (let q = 0; q < h; q++) { gapsEven[q] = s[2 * q + 1] - s[2 * q]; gapsOdd[q] = s[2 * q + 2] - s[2 * q + 1]; }
    let best = null;
    for (let j = 0; j < m; j += 2) {
      const left = gapsEven.subarray(0, j / 2), right = gapsOdd.subarray(j / 2);
      const key = [pairwiseSum(left) + pairwiseSum(right), sumSq(left) + sumSq(right), Math.abs(j - Math.floor(m / 2))];
      const less = best === null || key[0] < best[0][0] || (key[0] === best[0][0] &&
        (key[1] < best[0][1] || (key[1] === best[0][1] && key[2] < best[0][2])));
      if (less) best = [key, j];
    }
    const j = best[1];
    const rest = [];
    for (let q = 0; q < m; q++) if (q !== j) rest.push(q);
    for (let p = 0; p < m - 1; p += 2) pairs.push([order[rest[p]], order[rest[p + 1]]]);
    return { pairs, leftover: order[j] };
  }

  // centrosymmetric_pairing(v) (order="ascending")
  function centrosymmetricPairing(v) {
    const { pairs, leftover } = nearestPairing(v), m = v.length, out = new Float64Array(m);
    pairs.forEach(([a, b], slot) => { out[slot] = v[a]; out[m - 1 - slot] = v[b]; });
    if (leftover !== null) out[Math.floor(m / 2)] = v[leftover];
    return out;
  }

  // placement_score of one run's metrics {R, depth, diverged}
  function placementScore(mt, exchange) {
    if (mt.diverged || Number.isNaN(mt.R)) return -Infinity;
    return mt.R - (mt.depth > exchange ? 1.0 : 0.0);
  }

  // The best candidate: the largest score, ties to the earlier name (plan_parts).
  function best(names, scores) {
    let b = null;
    for (const name of names) if (b === null || scores[name] > scores[b]) b = name;
    return b;
  }

  const api = { PartsError, readParts, planInputs, relative, counts, sortedPlacement, nearestPairing,
    centrosymmetricPairing, placementScore, best, pairwiseSum, repr, reprFloat, formatG, strip, splitlines, utf8Error };
  root.FpuParts = api;
  if (typeof module !== "undefined" && module.exports) module.exports = api;
})(typeof self !== "undefined" ? self : globalThis);
