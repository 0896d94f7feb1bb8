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
  const base = Float64Array.from(M.positions);
  const R = M.responses.map((r) => Float64Array.from(r));
  const L = M.landmarks.map((l) => Float64Array.from(l.responses));
  const u = new Float64Array(3 * nv);
  const plan = {};
  for (const seg of M.segments) {
    plan[seg] = {};
    for (const [f] of FIELDS) plan[seg][f] = 0;
  }
  let full = null; // the last full solve: {toml, u}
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

  // ---- drawing -----------------------------------------------------------------------
  const canvas = $('view');
  const gl = canvas.getContext('webgl', { alpha: false, antialias: true, preserveDrawingBuffer: true });
  const view = { az: 0, el: 0.12, zoom: 1 };
  const STOPS = [[0.23, 0.30, 0.75], [0.35, 0.70, 0.90], [0.55, 0.85, 0.45], [0.98, 0.80, 0.25], [0.85, 0.15, 0.10]];
  const BONE = [0.92, 0.88, 0.78];

  function colour(t) {
    const x = Math.min(Math.max(t, 0), 1) * (STOPS.length - 1);
    const i = Math.min(Math.floor(x), STOPS.length - 2);
    const f = x - i;
    return [0, 1, 2].map((k) => STOPS[i][k] * (1 - f) + STOPS[i + 1][k] * f);
  }

  const skinCount = M.skin.length;
  const boneCount = M.bone.length;
  let g = null;
  if (gl) g = setupGl();
  else say('WebGL is not available in this browser: the tables still follow the sliders.');

  function shader(type, src) {
    const s = gl.createShader(type);
    gl.shaderSource(s, src);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
    return s;
  }

  function setupGl() {
    const vs = 'attribute vec3 p; attribute vec3 n; attribute vec3 col; uniform mat4 mvp;' +
      'varying vec3 vn; varying vec3 vc; void main() { gl_Position = mvp * vec4(p, 1.0); vn = n; vc = col; }';
    const fs = 'precision mediump float; varying vec3 vn; varying vec3 vc; uniform vec3 light; uniform float alpha;' +
      'void main() { float d = abs(dot(normalize(vn), light)); vec3 c = vc * (0.3 + 0.7 * d) + vec3(0.1) * pow(d, 24.0);' +
      ' gl_FragColor = vec4(c, alpha); }';
    const prog = gl.createProgram();
    gl.attachShader(prog, shader(gl.VERTEX_SHADER, vs));
    gl.attachShader(prog, shader(gl.FRAGMENT_SHADER, fs));
    gl.linkProgram(prog);
    gl.useProgram(prog);
    const big = nv > 65535;
    if (big && !gl.getExtension('OES_element_index_uint')) throw new Error('the model has too many vertices for this WebGL');
    const Index = big ? Uint32Array : Uint16Array;
    const buffer = (attr, data) => {
      const b = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, b);
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.DYNAMIC_DRAW);
      const loc = gl.getAttribLocation(prog, attr);
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, 3, gl.FLOAT, false, 0, 0);
      return b;
    };
    const all = new Index(skinCount + boneCount);
    all.set(M.skin, 0);
    all.set(M.bone, skinCount);
    const ib = gl.createBuffer();
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ib);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, all, gl.STATIC_DRAW);
    return {
      prog: prog, type: big ? gl.UNSIGNED_INT : gl.UNSIGNED_SHORT, size: big ? 4 : 2,
      pos: buffer('p', new Float32Array(3 * nv)), nor: buffer('n', new Float32Array(3 * nv)),
      col: buffer('col', new Float32Array(3 * nv)),
      mvp: gl.getUniformLocation(prog, 'mvp'), light: gl.getUniformLocation(prog, 'light'),
      alpha: gl.getUniformLocation(prog, 'alpha'),
      xyz: new Float32Array(3 * nv), n: new Float32Array(3 * nv), rgb: new Float32Array(3 * nv),
    };
  }

  // The skin's bounding box: what the camera looks at.
  const box = (() => {
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    for (let v = 0; v < M.skin_vertices; v++) {
      for (let k = 0; k < 3; k++) {
        lo[k] = Math.min(lo[k], base[3 * v + k]);
        hi[k] = Math.max(hi[k], base[3 * v + k]);
      }
    }
    const centre = [0, 1, 2].map((k) => 0.5 * (lo[k] + hi[k]));
    return { centre: centre, radius: 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) };
  })();

  function normals(xyz, n, idx, from, count) {
    for (let t = from; t < from + count; t += 3) {
      const a = 3 * idx[t], b = 3 * idx[t + 1], c = 3 * idx[t + 2];
      const e1 = [xyz[b] - xyz[a], xyz[b + 1] - xyz[a + 1], xyz[b + 2] - xyz[a + 2]];
      const e2 = [xyz[c] - xyz[a], xyz[c + 1] - xyz[a + 1], xyz[c + 2] - xyz[a + 2]];
      const f = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
      for (const v of [a, b, c]) for (let k = 0; k < 3; k++) n[v + k] += f[k];
    }
  }

  function upload(disp, scale) {
    const { xyz, n, rgb } = g;
    for (let j = 0; j < 3 * nv; j++) xyz[j] = base[j] + disp[j];
    n.fill(0);
    normals(xyz, n, M.skin, 0, skinCount);
    normals(xyz, n, M.bone, 0, boneCount);
    for (let v = 0; v < nv; v++) {
      const c = v < M.skin_vertices
        ? colour(Math.hypot(disp[3 * v], disp[3 * v + 1], disp[3 * v + 2]) / scale) : BONE;
      rgb.set(c, 3 * v);
    }
    for (const [b, data] of [[g.pos, xyz], [g.nor, n], [g.col, rgb]]) {
      gl.bindBuffer(gl.ARRAY_BUFFER, b);
      gl.bufferSubData(gl.ARRAY_BUFFER, 0, data);
    }
  }

  function perspective(fovy, aspect, near, far) {
    const f = 1 / Math.tan(fovy / 2);
    return [f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) / (near - far), -1, 0, 0, 2 * far * near / (near - far), 0];
  }

  function lookAt(eye, at, up) {
    const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    const unit = (a) => { const l = Math.hypot(a[0], a[1], a[2]); return [a[0] / l, a[1] / l, a[2] / l]; };
    const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const z = unit(sub(eye, at));
    const x = unit(cross(up, z));
    const y = cross(z, x);
    return [x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0, -dot(x, eye), -dot(y, eye), -dot(z, eye), 1];
  }

  function multiply(a, b) {
    const o = new Array(16).fill(0);
    for (let i = 0; i < 4; i++) for (let j = 0; j < 4; j++) for (let k = 0; k < 4; k++) o[4 * j + i] += a[4 * k + i] * b[4 * j + k];
    return o;
  }

  function draw() {
    if (!g) return;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    gl.viewport(0, 0, w, h);
    // The eye: in front of the face (anterior is -y), turned about the vertical axis.
    const dir = [Math.sin(view.az) * Math.cos(view.el), -Math.cos(view.az) * Math.cos(view.el), Math.sin(view.el)];
    const dist = 3.2 * box.radius * view.zoom;
    const eye = [0, 1, 2].map((k) => box.centre[k] + dist * dir[k]);
    const mvp = multiply(perspective(0.6, w / h, dist / 20, dist * 4), lookAt(eye, box.centre, [0, 0, 1]));
    gl.uniformMatrix4fv(g.mvp, false, new Float32Array(mvp));
    const light = [dir[0] + 0.3 * Math.cos(view.az), dir[1] + 0.3 * Math.sin(view.az), dir[2] + 0.4];
    const ll = Math.hypot(light[0], light[1], light[2]);
    gl.uniform3f(g.light, light[0] / ll, light[1] / ll, light[2] / ll);
    gl.clearColor(0.11, 0.12, 0.14, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    // Each surface: depth first, then its nearest layer blended over what is behind it.
    const layer = (from, count, alpha) => {
      gl.colorMask(false, false, false, false);
      gl.depthFunc(gl.LESS);
      gl.drawElements(gl.TRIANGLES, count, g.type, from * g.size);
      gl.colorMask(true, true, true, true);
      gl.depthFunc(gl.LEQUAL);
      gl.uniform1f(g.alpha, alpha);
      gl.drawElements(gl.TRIANGLES, count, g.type, from * g.size);
    };
    if ($('show-bone').checked) layer(skinCount, boneCount, parseFloat($('bone-opacity').value));
    layer(0, skinCount, parseFloat($('skin-opacity').value));
  }

  function colourBar(scale) {
    const c = $('colour-bar');
    const x = c.getContext('2d');
    x.clearRect(0, 0, c.width, c.height);
    const grad = x.createLinearGradient(10, 0, c.width - 30, 0);
    STOPS.forEach((s, i) => grad.addColorStop(i / (STOPS.length - 1), 'rgb(' + s.map((v) => Math.round(255 * v)).join(',') + ')'));
    x.fillStyle = grad;
    x.fillRect(10, 4, c.width - 40, 16);
    x.fillStyle = '#e8e8e8';
    x.font = '12px sans-serif';
    for (let i = 0; i <= 4; i++) {
      const px = 10 + i * (c.width - 40) / 4;
      x.fillRect(px, 20, 1, 4);
      x.fillText((scale * i / 4).toFixed(scale >= 4 ? 1 : 2), px - 10, 36);
    }
    x.fillText('mm', c.width - 26, 17);
  }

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
    const showFull = $('show-full').checked && full && full.toml === planToml();
    const disp = showFull ? full.u : u;
    let max = 0;
    for (let v = 0; v < M.skin_vertices; v++) max = Math.max(max, Math.hypot(disp[3 * v], disp[3 * v + 1], disp[3 * v + 2]));
    const scale = Math.max(1, Math.ceil(2 * max) / 2);
    if (g) { upload(disp, scale); draw(); gl.finish(); }
    const lms = landmarks(c);
    tables(lms, ratios(lms));
    colourBar(scale);
    $('max-mm').textContent = max.toFixed(2);
    const ms = performance.now() - t0;
    $('update-ms').textContent = ms.toFixed(1);
    last = { update_ms: ms, max_skin_mm: max, webgl: !!g, landmarks: lms.map((l) => ({ name: l.name, displacement: l.d })) };
    $('prediction-json').textContent = JSON.stringify(last);
    return ms;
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
        input.addEventListener('input', () => { setValue(seg, f, parseFloat(input.value)); schedule(); });
        input.addEventListener('dblclick', () => { setValue(seg, f, 0); schedule(); });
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
      view.az -= 0.01 * (e.clientX - drag[0]);
      view.el = Math.max(-1.4, Math.min(1.4, view.el + 0.01 * (e.clientY - drag[1])));
      drag = [e.clientX, e.clientY];
      requestAnimationFrame(draw);
    });
    canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      view.zoom = Math.max(0.3, Math.min(4, view.zoom * Math.exp(0.001 * e.deltaY)));
      requestAnimationFrame(draw);
    }, { passive: false });
    window.addEventListener('resize', () => requestAnimationFrame(draw));
  }

  function setView(name) {
    view.az = { front: 0, right: -Math.PI / 2, left: Math.PI / 2 }[name] ?? view.az;
    view.el = 0.12;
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

  $('model-name').textContent = M.model + ', ' + M.responses_from;
  buildSliders();
  controls();
  update();
  if (applyQuery()) {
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
