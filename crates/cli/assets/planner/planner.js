// maxillo planner: the predicted face of an osteotomy plan, live.
//
// window.MAXILLO_MODEL (from /model.js) holds the skin and bone surfaces of the model and
// each vertex's 18 unit responses (per segment: 1 mm along x, y, z, then 1 rad about x, y, z
// through the segment's default pivot); a plan is their combination, the same that
// `maxillo face osteotomy --response` makes. Coordinates: DICOM LPS (x left, y posterior,
// z superior), mm. Query parameters such as ?mandible.advance=5&view=right move the sliders
// when the page opens, exactly as a slider move (?repeat=N: its update N times more, the
// median reported; ?solve=1 presses the full solve button).
'use strict';

(function () {
  const M = window.MAXILLO_MODEL;
  const FIELDS = [
    ['advance', 'mm', 'anterior +'], ['up', 'mm', 'superior +'], ['left', 'mm', "to the patient's left +"],
    ['pitch', 'deg', 'chin up +'], ['roll', 'deg', 'left side up +'], ['yaw', 'deg', 'chin to the left +'],
  ];
  const DEG = Math.PI / 180;
  const $ = (id) => document.getElementById(id);
  const nv = M.positions.length / 3;
  const R = M.responses.map((r) => Float64Array.from(r));
  const L = M.landmarks.map((l) => Float64Array.from(l.responses));
  const u = new Float64Array(3 * nv);
  const plan = {};
  for (const seg of M.segments) {
    plan[seg] = {};
    for (const [f] of FIELDS) plan[seg][f] = 0;
  }
  let full = null; // the last full solve: {toml, u}
  // with the mucosa sliding (serve --sliding): the server's contact prediction of the
  // plan, shown once it arrives in place of the page's own combination (contact is not
  // a combination of responses): {toml, u, lms, rs, iterations}
  let slid = null;
  let last = null; // the last fast prediction shown

  function say(text) { $('message').textContent = text; }

  // ---- the prediction ----------------------------------------------------------------
  // Coefficients of the unit responses: translation (left, -advance, up) mm, rotation
  // (-pitch, -roll, yaw) in radians, default pivots (as Move::translation, Move::rotation).
  function coefficients() {
    const c = new Float64Array(R.length);
    M.segments.forEach((seg, i) => {
      const s = plan[seg];
      const t = [s.left, -s.advance, s.up];
      const r = [-s.pitch * DEG, -s.roll * DEG, s.yaw * DEG];
      for (let k = 0; k < 3; k++) {
        c[6 * i + k] = t[k] + 0;
        c[6 * i + 3 + k] = r[k] + 0;
      }
    });
    return c;
  }

  function combine(c, fields, out) {
    out.fill(0);
    for (let i = 0; i < c.length; i++) {
      const ci = c[i];
      if (ci === 0) continue;
      const r = fields[i];
      for (let j = 0; j < out.length; j++) out[j] += ci * r[j];
    }
  }

  function landmarks(c) {
    return M.landmarks.map((l, i) => {
      const d = [0, 0, 0];
      for (let m = 0; m < c.length; m++) {
        if (c[m] === 0) continue;
        for (let k = 0; k < 3; k++) d[k] += c[m] * L[i][3 * m + k];
      }
      return { name: l.name, kind: l.kind, d: d, m: Math.hypot(d[0], d[1], d[2]) };
    });
  }

  function ratios(lms) {
    const by = {};
    for (const l of lms) by[l.name] = l.d;
    return M.ratios.filter((r) => by[r.soft] && by[r.hard]).map((r) => {
      const soft = -by[r.soft][1];
      const hard = -by[r.hard][1];
      const value = Math.abs(hard) >= M.min_hard_motion_mm ? soft / hard : null;
      const inside = value === null ? null : value >= r.range[0] && value <= r.range[1];
      return { name: r.name, value: value, range: r.range, inside: inside, source: r.source };
    });
  }

  const V = window.MaxilloView($('view'), M);
  const canvas = $('view');
  const look = () => ({
    bone: $('show-bone').checked, boneAlpha: parseFloat($('bone-opacity').value),
    skinAlpha: parseFloat($('skin-opacity').value),
  });
  const redraw = () => requestAnimationFrame(() => V.draw());
  if (!V.ok) say('WebGL is not available in this browser: the tables still follow the sliders.');

  // ---- tables ------------------------------------------------------------------------
  const f2 = (v) => (Math.abs(v) < 0.005 ? 0 : v).toFixed(2);
  const esc = (s) => String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;');

  function tables(lms, rs) {
    $('landmarks').tBodies[0].innerHTML = lms.map((l) =>
      '<tr><td>' + esc(l.name) + '</td><td>' + l.kind + '</td><td>' + l.d.map(f2).join('</td><td>') +
      '</td><td>' + f2(l.m) + '</td></tr>').join('');
    $('ratios').tBodies[0].innerHTML = rs.map((r) => {
      const cls = r.inside === null ? '' : r.inside ? 'inside' : 'outside';
      const mark = r.inside === null ? 'hard moves < ' + M.min_hard_motion_mm + ' mm' : r.inside ? 'inside' : 'outside';
      return '<tr title="' + esc(r.source) + '"><td>' + esc(r.name) + '</td><td>' + (r.value === null ? '-' : r.value.toFixed(2)) +
        '</td><td>' + r.range[0] + ' - ' + r.range[1] + '</td><td class="' + cls + '">' + mark + '</td></tr>';
    }).join('');
  }

  // ---- one update: combine, draw, tables; timed ---------------------------------------
  function update() {
    const t0 = performance.now();
    const c = coefficients();
    combine(c, R, u);
    const toml = planToml();
    const showFull = $('show-full').checked && full && full.toml === toml;
    const showSlid = !showFull && slid && slid.toml === toml;
    const disp = showFull ? full.u : showSlid ? slid.u : u;
    let max = 0;
    for (let v = 0; v < M.skin_vertices; v++) max = Math.max(max, Math.hypot(disp[3 * v], disp[3 * v + 1], disp[3 * v + 2]));
    const scale = Math.max(1, Math.ceil(2 * max) / 2);
    if (V.ok) { V.upload(disp, scale); V.draw(look()); V.finish(); }
    const lms = showSlid ? slid.lms : landmarks(c);
    tables(lms, showSlid ? slid.rs : ratios(lms));
    $('contact').textContent = showSlid ? 'mucosa sliding: contact solved (' + slid.iterations + ' iterations)' :
      M.sliding ? 'mucosa sliding: the contact follows when the sliders rest' : '';
    V.colourBar($('colour-bar'), scale);
    $('max-mm').textContent = max.toFixed(2);
    const ms = performance.now() - t0;
    $('update-ms').textContent = ms.toFixed(1);
    last = { update_ms: ms, max_skin_mm: max, webgl: V.ok, sliding: !!showSlid, landmarks: lms.map((l) => ({ name: l.name, displacement: l.d })) };
    $('prediction-json').textContent = JSON.stringify(last);
    return ms;
  }

  // ---- what the server says of the plan (soft tissue inside the bone), after a pause ---
  // (with the mucosa sliding also its contact prediction, shown at once)
  async function askCheck() {
    try {
      const toml = planToml();
      const s = await (await post('/api/check', 'the check')).json();
      $('check').textContent = s.warnings.join(' ');
      if (s.sliding && toml === planToml()) {
        slid = {
          toml: toml, u: Float64Array.from(s.vertex_displacements_mm), iterations: s.contact_iterations,
          lms: s.landmarks.map((l) => ({ name: l.name, kind: l.kind, d: l.displacement, m: l.magnitude })),
          rs: s.clinical_check.map((r) => ({ name: r.ratio, value: r.value, range: r.range, inside: r.inside, source: r.source })),
        };
        update();
      }
    } catch (e) {
      $('check').textContent = e.message;
    }
  }

  let checkTimer = null;
  function check() {
    clearTimeout(checkTimer);
    checkTimer = setTimeout(askCheck, 300);
  }

  let pending = false;
  function schedule() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => { pending = false; update(); });
  }

  // ---- the plan as TOML (what `face osteotomy --plan` reads) --------------------------
  function planToml() {
    const num = (x) => (Number.isInteger(x) ? x.toFixed(1) : String(x));
    const moved = M.segments.filter((s) => FIELDS.some(([f]) => plan[s][f] !== 0));
    let out = '# maxillo osteotomy plan (maxillo serve): mm and degrees, default pivots\n';
    for (const s of moved.length ? moved : [M.segments[0]]) {
      out += '\n[[move]]\nsegment = "' + s + '"\n';
      for (const [f] of FIELDS) if (plan[s][f] !== 0 || !moved.length) out += f + ' = ' + num(plan[s][f]) + '\n';
      if (!moved.length) break;
    }
    return out;
  }

  // ---- controls ----------------------------------------------------------------------
  const sliders = {};
  function setValue(seg, field, v) {
    plan[seg][field] = v;
    const s = sliders[seg + '.' + field];
    s.input.value = String(v);
    s.out.textContent = v.toFixed(1);
  }

  function buildSliders() {
    const box = $('segments');
    for (const seg of M.segments) {
      const fs = document.createElement('fieldset');
      fs.innerHTML = '<legend>' + seg + '</legend>';
      for (const [f, unit, hint] of FIELDS) {
        const lim = unit === 'mm' ? M.limits.translation_mm : M.limits.rotation_deg;
        const row = document.createElement('label');
        row.className = 'motion';
        row.title = hint + ' (double-click: 0)';
        row.innerHTML = '<span>' + f + ' ' + unit + '</span><input type="range" min="' + (-lim) + '" max="' + lim +
          '" step="' + (unit === 'mm' ? 0.1 : 0.5) + '" value="0" name="' + seg + '.' + f + '"><output>0.0</output>';
        const input = row.querySelector('input');
        sliders[seg + '.' + f] = { input: input, out: row.querySelector('output') };
        input.addEventListener('input', () => { setValue(seg, f, parseFloat(input.value)); schedule(); check(); });
        input.addEventListener('dblclick', () => { setValue(seg, f, 0); schedule(); check(); });
        fs.appendChild(row);
      }
      box.appendChild(fs);
    }
  }

  async function post(route, what) {
    const r = await fetch(route, { method: 'POST', headers: { 'Content-Type': 'application/toml' }, body: planToml() });
    if (!r.ok) {
      let m = r.status + ' ' + r.statusText;
      try { m = (await r.json()).error; } catch (e) { /* the status says it */ }
      throw new Error(what + ': ' + m);
    }
    return r;
  }

  function download(blob, name) {
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = name;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  }

  async function fullSolve() {
    const button = $('solve');
    button.disabled = true;
    say('solving the full large-deformation model...');
    const toml = planToml();
    try {
      const s = await (await post('/api/solve', 'the full solve')).json();
      full = { toml: toml, u: Float64Array.from(s.vertex_displacements_mm) };
      const d = s.difference_from_fast;
      $('solve-result').hidden = false;
      $('solve-summary').textContent = 'largest on the skin ' + d.max_skin_mm.toFixed(2) + ' mm, at a landmark ' +
        d.max_landmark_mm.toFixed(2) + ' mm (' + s.solver.increments + ' increments, ' + s.solver.time_s.toFixed(1) + ' s)';
      $('solve-landmarks').tBodies[0].innerHTML = d.landmarks.map((l) => '<tr><td>' + esc(l.name) + '</td><td>' +
        l.difference.map(f2).join('</td><td>') + '</td><td>' + f2(l.magnitude) + '</td></tr>').join('');
      say('');
    } catch (e) {
      say(e.message);
    } finally {
      button.disabled = false;
    }
  }

  function controls() {
    $('reset').addEventListener('click', () => {
      for (const s of M.segments) for (const [f] of FIELDS) setValue(s, f, 0);
      schedule();
      check();
    });
    $('solve').addEventListener('click', fullSolve);
    $('save-plan').addEventListener('click', async () => {
      try { download(await (await post('/api/plan.toml', 'the plan')).blob(), 'plan.toml'); } catch (e) { say(e.message); }
    });
    $('save-stl').addEventListener('click', async () => {
      try { download(await (await post('/api/skin.stl', 'the skin')).blob(), 'skin_predicted.stl'); } catch (e) { say(e.message); }
    });
    for (const id of ['show-bone', 'skin-opacity', 'bone-opacity', 'show-full']) $(id).addEventListener('input', schedule);
    for (const b of document.querySelectorAll('[data-view]')) {
      b.addEventListener('click', () => { setView(b.dataset.view); schedule(); });
    }
    let drag = null;
    canvas.addEventListener('pointerdown', (e) => { drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
    canvas.addEventListener('pointerup', () => { drag = null; });
    canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      V.view.az -= 0.01 * (e.clientX - drag[0]);
      V.view.el = Math.max(-1.4, Math.min(1.4, V.view.el + 0.01 * (e.clientY - drag[1])));
      drag = [e.clientX, e.clientY];
      redraw();
    });
    canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      V.view.zoom = Math.max(0.3, Math.min(4, V.view.zoom * Math.exp(0.001 * e.deltaY)));
      redraw();
    }, { passive: false });
    window.addEventListener('resize', () => redraw());
  }

  function setView(name) {
    V.view.az = { front: 0, right: -Math.PI / 2, left: Math.PI / 2 }[name] ?? V.view.az;
    V.view.el = 0.12;
  }

  // ?segment.field=value: moves the slider as a user would; ?view=front|right|left.
  function applyQuery() {
    const q = new URLSearchParams(window.location.search);
    const bad = [];
    let moved = false;
    for (const [k, v] of q) {
      if (k === 'view') { setView(v); moved = true; continue; }
      if (k === 'repeat' || k === 'solve') continue;
      const s = sliders[k];
      const x = Number(v);
      if (!s || !Number.isFinite(x) || Math.abs(x) > Number(s.input.max)) { bad.push(k + '=' + v); continue; }
      const [seg, f] = k.split('.');
      setValue(seg, f, x);
      moved = true;
    }
    if (bad.length) say('ignored: ' + bad.join(', ') + ' (expected segment.field=value within the limits)');
    return moved;
  }

  const skin = M.tissue && M.tissue.dermis_young_kpa != null
    ? '; skin: dermis ' + M.tissue.dermis_young_kpa.toFixed(0) + ' kPa, hypodermis ' + M.tissue.hypodermis_young_kpa.toFixed(0) + ' kPa'
    : '';
  $('model-name').textContent = M.model + ', ' + M.responses_from + skin + (M.sliding ? '; mucosa sliding' : '');
  buildSliders();
  controls();
  update();
  if (applyQuery()) {
    askCheck();
    // ?repeat=N: the move's update N times more; the page reports the median.
    const n = Math.min(Math.max(parseInt(new URLSearchParams(window.location.search).get('repeat'), 10) || 0, 0), 50);
    const times = [update()];
    for (let i = 0; i < n; i++) times.push(update());
    const sorted = times.slice().sort((a, b) => a - b);
    last.update_ms = sorted[Math.floor(sorted.length / 2)];
    last.update_ms_each = times;
    $('update-ms').textContent = last.update_ms.toFixed(1);
    $('prediction-json').textContent = JSON.stringify(last);
  }
  // ?solve=1: the full solve button, pressed.
  if (new URLSearchParams(window.location.search).get('solve') === '1') fullSolve();
})();
