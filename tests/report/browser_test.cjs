// Opens urtrace reports in headless Chromium (Debian's, driven by playwright-core) and checks
// what a person would see: every figure drawn with data, the 3D views drawn (non-blank pixels)
// and replaying (pixels change after pressing play), no console errors, and every number of the
// tables equal to the file it names (read here from disk, independently of the page's writer).
//
//   node browser_test.cjs SCREENSHOT_DIR REPORT_DIR...
//
// Prints one line per page and "N passed, N failed"; exits 1 on any failure.
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');
const zlib = require('zlib');
const { chromium } = require('playwright-core');

const failures = [];
let passed = 0;
function check(ok, page, what) {
  if (ok) {
    passed += 1;
  } else {
    failures.push(page + ': ' + what);
    console.log('FAIL ' + page + ': ' + what);
  }
}

// the value a table cell names: "summary.json#/metrics/ec_max_m", "A / B" (a ratio), or
// "tables/t.csv#row=2&column=kp"
const fileCache = new Map();
function readSource(dir, file) {
  const full = path.join(dir, file);
  if (!fileCache.has(full)) fileCache.set(full, fs.readFileSync(full, 'utf8'));
  return fileCache.get(full);
}
function csvRows(text) {
  const rows = [];
  let row = [], cell = '', quoted = false;
  for (let i = 0; i < text.length; ++i) {
    const ch = text[i];
    if (quoted) {
      if (ch === '"' && text[i + 1] === '"') { cell += '"'; ++i; }
      else if (ch === '"') quoted = false;
      else cell += ch;
    } else if (ch === '"') quoted = true;
    else if (ch === ',') { row.push(cell); cell = ''; }
    else if (ch === '\n') { row.push(cell); rows.push(row); row = []; cell = ''; }
    else if (ch !== '\r') cell += ch;
  }
  if (cell !== '' || row.length) { row.push(cell); rows.push(row); }
  return rows;
}
function resolveOne(dir, source) {
  const [file, fragment] = source.split('#');
  const text = readSource(dir, file);
  if (file.endsWith('.json')) {
    let v = JSON.parse(text);
    for (const raw of fragment.split('/').slice(1)) {
      const key = raw.replace(/~1/g, '/').replace(/~0/g, '~');
      if (v === null || v === undefined) return undefined;
      v = v[Array.isArray(v) ? Number(key) : key];
    }
    return v;
  }
  const params = new URLSearchParams(fragment);
  const rows = csvRows(text);
  const c = rows[0].indexOf(params.get('column'));
  const r = Number(params.get('row'));
  if (c < 0 || !(r >= 1) || r >= rows.length) return undefined;
  return Number(rows[r][c]);
}
function resolve(dir, source) {
  const parts = source.split(' / ');
  if (parts.length === 2) return resolveOne(dir, parts[0]) / resolveOne(dir, parts[1]);
  return resolveOne(dir, source);
}

// the pixels of a PNG screenshot (8-bit RGB or RGBA, not interlaced: what Chromium writes)
function decodePng(buf) {
  let at = 8, width = 0, height = 0, channels = 0;
  const idat = [];
  while (at < buf.length) {
    const len = buf.readUInt32BE(at), type = buf.toString('ascii', at + 4, at + 8);
    const data = buf.subarray(at + 8, at + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0) throw new Error('unexpected PNG format');
      channels = data[9] === 6 ? 4 : data[9] === 2 ? 3 : 0;
      if (!channels) throw new Error('unexpected PNG colour type ' + data[9]);
    } else if (type === 'IDAT') idat.push(data);
    at += 12 + len;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels, px = Buffer.alloc(height * stride);
  for (let y = 0; y < height; ++y) {
    const f = raw[y * (stride + 1)], src = y * (stride + 1) + 1;
    for (let x = 0; x < stride; ++x) {
      const a = x >= channels ? px[y * stride + x - channels] : 0;
      const b = y > 0 ? px[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? px[(y - 1) * stride + x - channels] : 0;
      const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
      const pred = f === 0 ? 0 : f === 1 ? a : f === 2 ? b : f === 3 ? (a + b) >> 1
                 : pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      px[y * stride + x] = (raw[src + x] + pred) & 255;
    }
  }
  return { width, height, channels, px };
}

// the share of an element's screenshot that differs from its most common colour (the background)
function inkShare(png) {
  const counts = new Map();
  const { px, channels } = png, n = png.width * png.height;
  for (let i = 0; i < n; ++i) {
    const key = (px[i * channels] << 16) | (px[i * channels + 1] << 8) | px[i * channels + 2];
    counts.set(key, (counts.get(key) || 0) + 1);
  }
  let most = 0;
  for (const v of counts.values()) most = Math.max(most, v);
  return { ink: 1 - most / n, colours: counts.size };
}

async function nonBlankAndHash(page, selector, index) {
  return page.evaluate(([sel, i]) => {
    const canvas = document.querySelectorAll(sel)[i];
    const c = document.createElement('canvas');
    c.width = canvas.width;
    c.height = canvas.height;
    const g = c.getContext('2d');
    g.drawImage(canvas, 0, 0);
    const px = g.getImageData(0, 0, c.width, c.height).data;
    // the background is the first pixel's colour; count the others and hash the image
    let other = 0, hash = 0;
    for (let k = 0; k < px.length; k += 4) {
      if (px[k] !== px[0] || px[k + 1] !== px[1] || px[k + 2] !== px[2]) other += 1;
      hash = (hash * 31 + px[k] * 7 + px[k + 1] * 3 + px[k + 2]) >>> 0;
    }
    return { other, total: px.length / 4, hash };
  }, [selector, index]);
}

// `target`: a run directory (its report.html) or an export's page (OUT.report.html), whose
// numbers name files beside it
async function testReport(context, target, shots) {
  const page_file = target.endsWith('.html');
  const dir = page_file ? path.dirname(target) : target;
  const name = page_file ? path.basename(target, '.report.html') : path.basename(dir);
  const file = page_file ? target : path.join(dir, 'report.html');
  const page = await context.newPage();
  const errors = [];
  const requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => { if (!r.url().startsWith('file://') && !r.url().startsWith('data:')) requests.push(r.url()); });
  await page.setViewportSize({ width: 1280, height: 900 });
  const opened = Date.now();
  await page.goto('file://' + path.resolve(file));
  await page.waitForFunction(() => window.urtraceReport && window.urtraceReport.ready, null,
                             { timeout: 120000 });
  const firstScreenS = (Date.now() - opened) / 1000;

  // the figures are drawn as they come into view (report.js): scroll to each in turn and wait for
  // it, as a reader would; the time to the first screen and to the last figure is measured
  const ids = await page.evaluate(() =>
    JSON.parse(document.getElementById('urtrace-data').textContent).figures.map((f) => f.id));
  for (const id of ids) {
    const el = await page.$('[data-figure="' + id + '"]');
    if (!el) continue;
    await el.scrollIntoViewIfNeeded();
    await page.waitForFunction((i) => window.urtraceReport.drawMs[i] !== undefined, id,
                               { timeout: 60000 }).catch(() => {});
  }
  const allS = (Date.now() - opened) / 1000;
  const timing = await page.evaluate(() => {
    const ms = Object.values(window.urtraceReport.drawMs);
    return { drawn: ms.length, sumMs: ms.reduce((a, b) => a + b, 0), maxMs: Math.max(0, ...ms) };
  });
  const bytes = fs.statSync(file).size;
  console.log(name + ': load ' + (bytes / 1e6).toFixed(2) + ' MB; first screen drawn in ' +
              firstScreenS.toFixed(2) + ' s, every figure (' + timing.drawn + ') after scrolling in ' +
              allS.toFixed(2) + ' s; drawing itself ' + (timing.sumMs / 1000).toFixed(2) +
              ' s, the slowest figure ' + (timing.maxMs / 1000).toFixed(2) + ' s');

  // every figure on the page is drawn, with data
  const figures = await page.evaluate(() => {
    const data = JSON.parse(document.getElementById('urtrace-data').textContent);
    const r = window.urtraceReport;
    return data.figures.map((f) => {
      if (f.kind === 'replay3d') {
        const v = r.viewers[f.id];
        return { id: f.id, kind: f.kind, drawn: !!v, frames: v ? v.frames() : 0 };
      }
      const el = r.plots[f.id];
      const traces = el ? el.data : [];
      let points = 0;
      for (const t of traces) points += (t.x ? t.x.length : 0) + (t.z && !t.x ? t.z.length : 0);
      const svgPaths = el ? el.querySelectorAll('.scatterlayer path, .barlayer path').length : 0;
      const gl = el ? el.querySelectorAll('canvas').length : 0;
      // every axis's title as drawn: a 2D plot's x and y axes (yaxis2... for stacked facets), a
      // 3D scene's x, y and z
      const titles = [];
      const layout = el ? el.layout : {};
      for (const [key, axis] of Object.entries(layout || {}))
        if (/^[xy]axis\d*$/.test(key) && !layout.scene)
          titles.push([key, (axis.title && axis.title.text) || '']);
      if (layout && layout.scene)
        for (const k of ['xaxis', 'yaxis', 'zaxis'])
          titles.push(['scene.' + k, (layout.scene[k] && layout.scene[k].title &&
                                      layout.scene[k].title.text) || '']);
      return { id: f.id, kind: f.kind, drawn: !!el, traces: traces.length, points, svgPaths, gl,
               titles };
    });
  });
  check(figures.length > 0, name, 'the page has figures');
  for (const f of figures) {
    check(f.drawn, name, f.id + ' drawn');
    if (f.kind === 'replay3d') check(f.frames > 1, name, f.id + ' has frames');
    else check(f.traces > 0 && f.points > 0 && (f.svgPaths > 0 || f.gl > 0), name,
               f.id + ' has data (' + f.traces + ' traces, ' + f.points + ' points)');
    // an axis title names its quantity and its unit ("[m]"), unless it counts (generations,
    // evaluations, joints) or is dimensionless and says so
    for (const [axis, title] of f.titles || [])
      check(title !== '' && (/\[.+\]/.test(title) || /dimensionless|generation|evaluations|joint|arm|log10/i.test(title)),
            name, f.id + ' ' + axis + ' titled with its unit ("' + title + '")');
  }
  check((await page.evaluate(() => window.urtraceReport.contextsLost)) === 0, name,
        'no WebGL context lost');
  check((await page.evaluate(() => window.urtraceReport.errors.length)) === 0, name,
        'no drawing errors: ' + (await page.evaluate(() => window.urtraceReport.errors.join('; '))));

  // what a person sees of each figure: its screenshot is not blank; the 3D ones (WebGL) too
  for (const f of figures) {
    const el = await page.$('[data-figure="' + f.id + '"]');
    await el.scrollIntoViewIfNeeded();
    const png = await el.screenshot({ path: path.join(shots, name + '-' + f.id + '.png') });
    const { ink, colours } = inkShare(decodePng(png));
    check(ink > 0.005 && colours > 8, name, f.id + ' shows something (' + (100 * ink).toFixed(1) +
          ' % ink, ' + colours + ' colours)');
    if (f.gl > 0) {
      // a WebGL plot: the gl canvas itself drew (plotly's 3D scene)
      const glInk = await page.$eval('[data-figure="' + f.id + '"]', (e) => {
        const c = e.querySelector('.gl-container canvas') || e.querySelector('canvas');
        return c ? c.width * c.height : 0;
      });
      check(glInk > 0, name, f.id + ' has a WebGL canvas');
    }
  }

  // every replay: non-blank, and its pixels change after pressing play
  const replays = await page.$$('.replay');
  for (let i = 0; i < replays.length; ++i) {
    await replays[i].scrollIntoViewIfNeeded();
    const before = await nonBlankAndHash(page, '.replay-canvas', i);
    check(before.other > before.total * 0.01, name, 'replay ' + i + ' drew the arm (' + before.other + ' of ' + before.total + ' pixels)');
    const frameBefore = await page.evaluate((k) => Object.values(window.urtraceReport.viewers)[k].frame, i);
    await (await replays[i].$('[data-role="play"]')).click();
    await page.waitForTimeout(1500);
    const after = await nonBlankAndHash(page, '.replay-canvas', i);
    const frameAfter = await page.evaluate((k) => Object.values(window.urtraceReport.viewers)[k].frame, i);
    check(frameAfter > frameBefore, name, 'replay ' + i + ' advanced (frame ' + frameBefore + ' -> ' + frameAfter + ')');
    check(after.hash !== before.hash, name, 'replay ' + i + ' pixels changed after play');
    // rotate with the mouse: the view changes
    const box = await (await replays[i].$('canvas')).boundingBox();
    await page.evaluate((k) => Object.values(window.urtraceReport.viewers)[k].pause(), i);
    const still = await nonBlankAndHash(page, '.replay-canvas', i);
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width / 2 + 120, box.y + box.height / 2 + 30, { steps: 8 });
    await page.mouse.up();
    const turned = await nonBlankAndHash(page, '.replay-canvas', i);
    check(turned.hash !== still.hash, name, 'replay ' + i + ' rotates with the mouse');
  }

  // every number in the tables equals its source, shown to its digits
  const cells = await page.$$eval('td[data-value]', (tds) => tds.map((td) => ({
    text: td.textContent, value: td.dataset.value, scale: td.dataset.scale,
    digits: td.dataset.digits, source: td.dataset.source || '' })));
  let sourced = 0;
  for (const c of cells) {
    const value = Number(c.value);
    const shown = Number((value * Number(c.scale)).toPrecision(Number(c.digits)));
    // the text is the value rounded to its digits (a tie, such as 0.03125 to 3 digits, may
    // round either way: C's printf rounds to even, JavaScript's toPrecision up)
    const scaled = value * Number(c.scale);
    const half = scaled === 0 ? 0 : 0.5 * Math.pow(10, Math.floor(Math.log10(Math.abs(scaled))) -
                                                   Number(c.digits) + 1);
    check(Number(c.text) === shown ||
          Math.abs(Number(c.text) - scaled) <= half * (1 + 1e-9), name,
          'cell "' + c.text + '" shows ' + shown);
    check(c.source !== '', name, 'cell "' + c.text + '" names its source');
    if (!c.source) continue;
    const truth = resolve(dir, c.source);
    check(typeof truth === 'number' && (truth === value || Math.abs(truth - value) <= 1e-15 * Math.abs(truth)),
          name, 'cell ' + c.source + ' = ' + c.value + ' (file: ' + truth + ')');
    sourced += 1;
  }
  check(sourced > 0, name, 'tables hold sourced numbers');

  // no user string ran as script: every payload of the hostile runs (hostile.toml, its directory
  // and the run directories' names) would set window.__urtracePwned; none may, and none may have
  // made an element of its own. On their pages each payload is shown, as text.
  const injected = await page.evaluate(() => ({
    pwned: window.__urtracePwned,
    elements: document.querySelectorAll('img, svg[onload], [onerror], [onload], [onmouseover], ' +
                                        'main script, header script').length,
    text: document.body.innerText,
  }));
  check(injected.pwned === undefined, name, 'no injected script ran (window.__urtracePwned = ' +
        injected.pwned + ')');
  check(injected.elements === 0, name, 'no injected element (' + injected.elements + ')');
  if (name.startsWith('hostile-')) {
    const payloads = [name, '</SCRIPT><img src=x onerror=window.__urtracePwned=1>',
                      '<ScRiPt>window.__urtracePwned=2</sCrIpT> & \'quotes\' "double"'];
    if (name.startsWith('hostile-plan')) payloads.push('</ScRiPt ><img src=x onerror=window.__urtracePwned=4>');
    for (const p of payloads)
      check(injected.text.includes(p), name, 'the page shows "' + p + '" as text');
  }
  check(errors.length === 0, name, 'no console errors: ' + errors.join(' | '));
  check(requests.length === 0, name, 'no network requests: ' + requests.join(' '));

  const shot = path.join(shots, name + '.png');
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: shot, fullPage: false });
  console.log(name + ': ' + figures.length + ' figures, ' + replays.length + ' 3D views, ' +
              cells.length + ' table numbers (' + sourced + ' traced), screenshot ' + shot);
  await page.close();
}

(async () => {
  const [shots, ...dirs] = process.argv.slice(2);
  if (!shots || dirs.length === 0) {
    console.error('usage: node browser_test.cjs SCREENSHOT_DIR REPORT_DIR...');
    process.exit(2);
  }
  fs.mkdirSync(shots, { recursive: true });
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'urtrace-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  try {
    for (const dir of dirs) {
      try {
        await testReport(context, dir, shots);
      } catch (e) {
        check(false, path.basename(dir), 'opening the report: ' + e.message);
      }
    }
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
  }
  console.log(passed + ' passed, ' + failures.length + ' failed');
  process.exit(failures.length ? 1 : 0);
})();
