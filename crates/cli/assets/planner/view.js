// maxillo planner, the picture: the skin (shaded, coloured by displacement magnitude) over
// the translucent bone surface, WebGL 1, no library. MaxilloView(canvas, model) draws the
// model of /model.js; `view` holds the camera (az about the vertical axis from the front,
// el above it, zoom).
'use strict';

window.MaxilloView = function (canvas, M) {
  const nv = M.positions.length / 3;
  const base = Float64Array.from(M.positions);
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
  const g = gl ? setupGl() : null;
  // What draw() shows: the bone or not, and the opacities.
  let look = { bone: true, boneAlpha: 0.45, skinAlpha: 0.7 };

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

  // The surfaces displaced by `disp` (3 per vertex, mm), the skin coloured by |disp| / scale.
  function upload(disp, scale) {
    if (!g) return;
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

  function draw(how) {
    if (how) look = how;
    if (!g) return;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    gl.viewport(0, 0, w, h);
    // The eye: in front of the face (anterior is -y), turned about the vertical axis.
    const dir = [Math.sin(view.az) * Math.cos(view.el), -Math.cos(view.az) * Math.cos(view.el), Math.sin(view.el)];
    // The face fits the narrower side of the drawing.
    const dist = 3.2 * box.radius * view.zoom / Math.min(1, w / h);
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
    if (look.bone) layer(skinCount, boneCount, look.boneAlpha);
    layer(0, skinCount, look.skinAlpha);
  }

  // The colour scale on a 2D canvas, 0 to `scale` mm.
  function colourBar(c, scale) {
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

  return {
    ok: !!g, view: view, upload: upload, draw: draw, colourBar: colourBar,
    finish: () => { if (g) gl.finish(); },
  };
};
