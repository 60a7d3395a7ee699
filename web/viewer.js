/* migumi view: the page's code (plain JavaScript, WebGL2, no library, no network).
 * The data block (id mg-data) is written by libmigumi (src/view/view.c); its format is
 * described in docs/viewer.md. ?test=1 runs the self-test used by
 * tests/test_view_browser.sh and writes its result into #mg-test-result. */
'use strict';
(function () {
  const errors = [];
  window.addEventListener('error', (e) => errors.push('error: ' + e.message));
  window.addEventListener('unhandledrejection', (e) => errors.push('unhandled rejection: ' + e.reason));
  document.addEventListener('securitypolicyviolation', (e) =>
    errors.push('blocked by the page policy: ' + e.blockedURI + ' (' + e.violatedDirective + ')'));
  const consoleError = console.error.bind(console);
  console.error = function (...args) { errors.push(args.join(' ')); consoleError(...args); };

  const $ = (id) => document.getElementById(id);
  const params = new URLSearchParams(location.search);
  const DATA = JSON.parse($('mg-data').textContent);
  const NP = DATA.parts.length;

  /* ---------------------------------------------------------------- decoding */
  function bytes(s) {
    const bin = atob(s);
    const u = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) u[i] = bin.charCodeAt(i);
    return u;
  }
  const LO = DATA.box.lo, HI = DATA.box.hi;
  /* uint16 xyz (little-endian) in the data box -> Float32Array */
  function points(s) {
    const u = bytes(s), n = u.length >> 1, f = new Float32Array(n);
    for (let i = 0; i < n; i++) {
      const c = i % 3, q = u[2 * i] | (u[2 * i + 1] << 8);
      f[i] = LO[c] + (q / 65535) * (HI[c] - LO[c]);
    }
    return f;
  }
  function indices(s, w) {
    const u = bytes(s), n = u.length / w, a = w === 2 ? new Uint16Array(n) : new Uint32Array(n);
    for (let i = 0; i < n; i++) {
      let v = 0;
      for (let k = w - 1; k >= 0; k--) v = v * 256 + u[w * i + k];
      a[i] = v;
    }
    return a;
  }
  /* {n:[loop lengths], p} -> array of Float32Array loops (xyz) */
  function loops(poly) {
    const p = points(poly.p), out = [];
    let o = 0;
    for (const n of poly.n) { out.push(p.subarray(3 * o, 3 * (o + n))); o += n; }
    return out;
  }

  /* ---------------------------------------------------------------- small matrix algebra (column-major) */
  const M4 = {
    ident() { return [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]; },
    mul(a, b) {
      const r = new Array(16);
      for (let c = 0; c < 4; c++)
        for (let rr = 0; rr < 4; rr++) {
          let s = 0;
          for (let k = 0; k < 4; k++) s += a[k * 4 + rr] * b[c * 4 + k];
          r[c * 4 + rr] = s;
        }
      return r;
    },
    persp(fovy, aspect, near, far) {
      const f = 1 / Math.tan(fovy / 2), nf = 1 / (near - far);
      return [f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) * nf, -1, 0, 0, 2 * far * near * nf, 0];
    },
    lookAt(eye, at, up) {
      const z = norm(sub(eye, at)), x = norm(cross(up, z)), y = cross(z, x);
      return [x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0,
        -dot(x, eye), -dot(y, eye), -dot(z, eye), 1];
    },
    /* rigid placement [r00 r01 r02 r10 ... r22 tx ty tz] (row-major rotation) + offset */
    place(p, off) {
      return [p[0], p[3], p[6], 0, p[1], p[4], p[7], 0, p[2], p[5], p[8], 0,
        p[9] + off[0], p[10] + off[1], p[11] + off[2], 1];
    },
    apply(m, v) {
      return [m[0] * v[0] + m[4] * v[1] + m[8] * v[2] + m[12], m[1] * v[0] + m[5] * v[1] + m[9] * v[2] + m[13],
        m[2] * v[0] + m[6] * v[1] + m[10] * v[2] + m[14]];
    },
  };
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function scale(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function norm(a) { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; }

  /* Rotation (row-major 3x3 in p[0..8]) <-> quaternion, for smooth assembly motion. */
  function quat(p) {
    const m00 = p[0], m01 = p[1], m02 = p[2], m10 = p[3], m11 = p[4], m12 = p[5], m20 = p[6], m21 = p[7], m22 = p[8];
    const t = m00 + m11 + m22;
    let q;
    if (t > 0) { const s = Math.sqrt(t + 1) * 2; q = [(m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, s / 4]; }
    else if (m00 > m11 && m00 > m22) { const s = Math.sqrt(1 + m00 - m11 - m22) * 2; q = [s / 4, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s]; }
    else if (m11 > m22) { const s = Math.sqrt(1 + m11 - m00 - m22) * 2; q = [(m01 + m10) / s, s / 4, (m12 + m21) / s, (m02 - m20) / s]; }
    else { const s = Math.sqrt(1 + m22 - m00 - m11) * 2; q = [(m02 + m20) / s, (m12 + m21) / s, s / 4, (m10 - m01) / s]; }
    return q;
  }
  function slerp(a, b, t) {
    let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    if (d < 0) { b = b.map((x) => -x); d = -d; }
    let wa = 1 - t, wb = t;
    if (d < 0.9995) { const th = Math.acos(d), s = Math.sin(th); wa = Math.sin((1 - t) * th) / s; wb = Math.sin(t * th) / s; }
    const q = [0, 1, 2, 3].map((k) => wa * a[k] + wb * b[k]);
    const l = Math.hypot(...q);
    return q.map((x) => x / l);
  }
  function quatRot(q) {
    const [x, y, z, w] = q;
    return [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
      2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
      2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)];
  }
  /* Placement of part i at assembly parameter key (between the two states around it). */
  function placementAt(i, key) {
    const st = DATA.states;
    let k = 0;
    while (k + 1 < st.length && st[k + 1].key <= key) k++;
    const a = st[k].place[i];
    if (k + 1 >= st.length || st[k].key === key) return a;
    const b = st[k + 1].place[i], t = (key - st[k].key) / (st[k + 1].key - st[k].key);
    const r = quatRot(slerp(quat(a), quat(b), t));
    return r.concat([0, 1, 2].map((c) => a[9 + c] + t * (b[9 + c] - a[9 + c])));
  }

  /* ---------------------------------------------------------------- state */
  const S = {
    method: 0, key: DATA.state || 0, explode: 0, axis: -1, secIndex: 0, flip: false,
    overlap: true, gap: true, paths: false, ghost: false, flat: false, hideParts: false,
    visible: DATA.parts.map(() => true),
    colors: DATA.parts.map((p) => hexColor(p.color)),
    yaw: -0.65, pitch: 0.5, dist: 300, target: [0, 0, 0], view: 0,
    playing: false, playDir: 1,
  };
  const maxKey = DATA.states.length ? DATA.states[DATA.states.length - 1].key : 0;
  function hexColor(h) { return [1, 3, 5].map((k) => parseInt(h.substr(k, 2), 16) / 255); }
  function toHex(c) { return '#' + c.map((x) => Math.round(x * 255).toString(16).padStart(2, '0')).join(''); }

  /* ---------------------------------------------------------------- WebGL */
  const canvas = $('mg-canvas');
  const gl = canvas.getContext('webgl2', { antialias: true, stencil: true, alpha: false });
  if (!gl) {
    noWebGL();
    return;
  }
  function noWebGL() {
    const msg = 'This viewer needs WebGL2, which this browser does not provide (or has turned off). ' +
      'The joint data is in this file; open it in a current Firefox, Chrome, Edge or Safari.';
    const c2 = canvas.getContext('2d');
    if (c2) {
      canvas.width = canvas.clientWidth || 600; canvas.height = canvas.clientHeight || 400;
      c2.fillStyle = '#f4f2ee'; c2.fillRect(0, 0, canvas.width, canvas.height);
      c2.fillStyle = '#222'; c2.font = '16px sans-serif';
      c2.fillText('WebGL2 is not available.', 20, 40);
    }
    const d = $('mg-nogl');
    d.textContent = msg;
    d.hidden = false;
    finishTest({ webgl: false });
  }

  function shader(type, src) {
    const s = gl.createShader(type);
    gl.shaderSource(s, src);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error('shader: ' + gl.getShaderInfoLog(s));
    return s;
  }
  function program(vs, fs) {
    const p = gl.createProgram();
    gl.attachShader(p, shader(gl.VERTEX_SHADER, vs));
    gl.attachShader(p, shader(gl.FRAGMENT_SHADER, fs));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error('program: ' + gl.getProgramInfoLog(p));
    const u = {};
    const n = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS);
    for (let i = 0; i < n; i++) { const a = gl.getActiveUniform(p, i); u[a.name] = gl.getUniformLocation(p, a.name); }
    return { p, u };
  }
  const VS = `#version 300 es
  layout(location = 0) in vec3 a_pos;
  uniform mat4 u_model, u_vp;
  out vec3 v_world, v_local;
  void main() {
    v_local = a_pos;
    vec4 w = u_model * vec4(a_pos, 1.0);
    v_world = w.xyz;
    gl_Position = u_vp * w;
  }`;
  const FS_SOLID = `#version 300 es
  precision highp float;
  in vec3 v_world, v_local;
  uniform vec3 u_color, u_eye;
  uniform float u_alpha;
  uniform vec4 u_clip;
  uniform bool u_flat;
  out vec4 o;
  void main() {
    if (dot(u_clip.xyz, v_local) > u_clip.w) discard;
    if (u_flat) { o = vec4(u_color, 1.0); return; }
    vec3 n = normalize(cross(dFdx(v_world), dFdy(v_world)));
    vec3 v = normalize(u_eye - v_world);
    if (dot(n, v) < 0.0) n = -n;
    vec3 l1 = normalize(v + vec3(0.3, 0.2, 0.6)), l2 = normalize(vec3(-0.5, -0.3, 0.8));
    float d = 0.35 + 0.55 * max(dot(n, l1), 0.0) + 0.2 * max(dot(n, l2), 0.0);
    vec3 c = u_color * d + 0.12 * pow(max(dot(reflect(-l1, n), v), 0.0), 24.0);
    if (!gl_FrontFacing) c *= 0.55;
    o = vec4(c, u_alpha);
  }`;
  const FS_FLAT = `#version 300 es
  precision highp float;
  in vec3 v_world, v_local;
  uniform vec4 u_rgba, u_clip;
  out vec4 o;
  void main() {
    if (dot(u_clip.xyz, v_local) > u_clip.w) discard;
    o = u_rgba;
  }`;
  let P_SOLID, P_FLAT;
  try {
    P_SOLID = program(VS, FS_SOLID);
    P_FLAT = program(VS, FS_FLAT);
  } catch (e) {
    console.error(String(e));
    noWebGL();
    return;
  }

  function buffer(data, target) {
    const b = gl.createBuffer();
    gl.bindBuffer(target || gl.ARRAY_BUFFER, b);
    gl.bufferData(target || gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
    return b;
  }
  /* A drawable: vertex array of xyz (optionally indexed). */
  function drawable(pos, idx) {
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    buffer(pos);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
    let type = 0;
    if (idx) { buffer(idx, gl.ELEMENT_ARRAY_BUFFER); type = idx instanceof Uint16Array ? gl.UNSIGNED_SHORT : gl.UNSIGNED_INT; }
    gl.bindVertexArray(null);
    return { vao, count: idx ? idx.length : pos.length / 3, type };
  }
  function drawIt(d, mode) {
    if (!d || !d.count) return;
    gl.bindVertexArray(d.vao);
    if (d.type) gl.drawElements(mode, d.count, d.type, 0); else gl.drawArrays(mode, 0, d.count);
  }
  /* Triangle fans of every loop of one plane (for the even-odd stencil fill). */
  function fanArray(ls) {
    let n = 0;
    for (const l of ls) n += Math.max(0, l.length / 3 - 2) * 9;
    const a = new Float32Array(n);
    let o = 0;
    for (const l of ls)
      for (let k = 1; k + 1 < l.length / 3; k++) {
        a.set(l.subarray(0, 3), o); a.set(l.subarray(3 * k, 3 * k + 3), o + 3); a.set(l.subarray(3 * k + 3, 3 * k + 6), o + 6);
        o += 9;
      }
    return a;
  }
  /* Closed loops as line segments; `axis` >= 0: every point's axis coordinate set to at. */
  function lineArray(ls, axis, at) {
    let n = 0;
    for (const l of ls) n += (l.length / 3) * 6;
    const a = new Float32Array(n);
    let o = 0;
    for (const l of ls) {
      const m = l.length / 3;
      for (let k = 0; k < m; k++) {
        const j = (k + 1) % m;
        a.set(l.subarray(3 * k, 3 * k + 3), o); a.set(l.subarray(3 * j, 3 * j + 3), o + 3);
        o += 6;
      }
    }
    if (axis >= 0) for (let i = axis; i < n; i += 3) a[i] = at;
    return a;
  }
  /* Side walls of extruded loops between z0 and z1 along axis. */
  function wallArray(ls, axis, z0, z1, out) {
    for (const l of ls) {
      const m = l.length / 3;
      for (let k = 0; k < m; k++) {
        const j = (k + 1) % m;
        const a = [l[3 * k], l[3 * k + 1], l[3 * k + 2]], b = [l[3 * j], l[3 * j + 1], l[3 * j + 2]];
        const a0 = a.slice(), a1 = a.slice(), b0 = b.slice(), b1 = b.slice();
        a0[axis] = z0; b0[axis] = z0; a1[axis] = z1; b1[axis] = z1;
        out.push(...a0, ...b0, ...b1, ...a0, ...b1, ...a1);
      }
    }
  }

  /* ---------------------------------------------------------------- scene per method */
  const methods = DATA.methods.map(buildMethod);
  function buildMethod(m) {
    const meshes = m.meshes.map((x) => {
      const pos = points(x.v);
      const d = drawable(pos, indices(x.t, x.iw));
      d.pos = pos;
      return d;
    });
    const R = m.regions, ax = R.axis;
    const region = (which) => {
      const walls = [];
      R[which].walls.forEach((w, s) => wallArray(loops(w), ax, R.z[s], R.z[s + 1], walls));
      const caps = R[which].caps.map((c) => drawable(fanArray(loops(c)))).filter((d) => d.count);
      return { walls: drawable(new Float32Array(walls)), caps, nloops: R[which].walls.reduce((s, w) => s + w.n.length, 0) };
    };
    const paths = DATA.parts.map(() => []);
    m.cuts.forEach((c) => { if (c.path.n.length) paths[c.part].push({ normal: c.normal, loops: loops(c.path) }); });
    return {
      m, meshes, overlap: region('overlap'), gap: region('gap'),
      pathLines: paths.map((ps) => drawable(lineArray(ps.flatMap((p) => p.loops), -1, 0))),
      paths,
      sectionCache: {},
    };
  }
  /* Section caps (fans) and outlines of part i at position k along axis, built on demand. */
  function sectionOf(me, axis, k, i) {
    const key = axis + ':' + k + ':' + i;
    if (!me.sectionCache[key]) {
      const ls = loops(me.m.sections[axis].parts[k][i]);
      const z = me.m.sections[axis].z[k];
      const pl = me.paths[i].filter((p) => Math.abs(p.normal[axis]) > 0.999).flatMap((p) => p.loops);
      me.sectionCache[key] = { fill: drawable(fanArray(ls)), line: drawable(lineArray(ls, -1, 0)),
        path: drawable(lineArray(pl, axis, z)) };
    }
    return me.sectionCache[key];
  }

  /* ---------------------------------------------------------------- camera */
  const FOV = 35 * Math.PI / 180;
  function partMatrix(i) {
    const off = scale(DATA.explode[i], S.explode * 1.2);
    return M4.place(placementAt(i, S.key), off);
  }
  function sceneBox() {
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    const me = methods[S.method];
    for (let i = 0; i < NP; i++) {
      if (!S.visible[i]) continue;
      const M = partMatrix(i), p = me.meshes[i].pos;
      for (let k = 0; k < p.length; k += 3 * Math.max(1, Math.floor(p.length / 3000))) {
        const w = M4.apply(M, [p[k], p[k + 1], p[k + 2]]);
        lo = lo.map((x, c) => Math.min(x, w[c])); hi = hi.map((x, c) => Math.max(x, w[c]));
      }
    }
    if (!(lo[0] <= hi[0])) { lo = LO.slice(); hi = HI.slice(); }
    return { lo, hi };
  }
  function fit() {
    const b = sceneBox();
    S.target = scale(add(b.lo, b.hi), 0.5);
    const r = 0.5 * Math.hypot(...sub(b.hi, b.lo));
    const aspect = canvas.width / Math.max(1, canvas.height);
    S.dist = (r / Math.sin(FOV / 2)) * (aspect < 1 ? 1 / aspect : 1) * 1.02;
    draw();
  }
  const VIEWS = [[-0.65, 0.5], [0, 0], [0, Math.PI / 2 - 1e-3], [Math.PI / 2, 0]];
  function eye() {
    const cp = Math.cos(S.pitch);
    return add(S.target, scale([Math.sin(S.yaw) * cp, -Math.cos(S.yaw) * cp, Math.sin(S.pitch)], S.dist));
  }
  function viewProj() {
    const aspect = canvas.width / Math.max(1, canvas.height);
    const P = M4.persp(FOV, aspect, S.dist * 0.02, S.dist * 10);
    return M4.mul(P, M4.lookAt(eye(), S.target, [0, 0, 1]));
  }

  /* ---------------------------------------------------------------- drawing */
  function resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr)), h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  }
  function useFlat(vp, model, rgba, clip) {
    gl.useProgram(P_FLAT.p);
    gl.uniform4fv(P_FLAT.u.u_clip, clip || [0, 0, 0, 0]);
    gl.uniformMatrix4fv(P_FLAT.u.u_vp, false, vp);
    gl.uniformMatrix4fv(P_FLAT.u.u_model, false, model);
    gl.uniform4fv(P_FLAT.u.u_rgba, rgba);
  }
  /* Even-odd fill of coplanar fans: toggle the stencil, then colour where it is set. */
  function stencilFill(d, vp, model, rgba, depthTest, clip) {
    if (!d.count) return;
    gl.enable(gl.STENCIL_TEST);
    if (depthTest) gl.enable(gl.DEPTH_TEST); else gl.disable(gl.DEPTH_TEST);
    gl.depthMask(false);
    useFlat(vp, model, rgba, clip);
    gl.colorMask(false, false, false, false);
    gl.stencilFunc(gl.ALWAYS, 0, 0xff);
    gl.stencilOp(gl.KEEP, gl.KEEP, gl.INVERT);
    drawIt(d, gl.TRIANGLES);
    gl.colorMask(true, true, true, true);
    gl.stencilFunc(gl.NOTEQUAL, 0, 0xff);
    gl.stencilOp(gl.ZERO, gl.ZERO, gl.ZERO);
    drawIt(d, gl.TRIANGLES);
    gl.disable(gl.STENCIL_TEST);
    gl.depthMask(true);
  }
  /* The half between the plane and the eye is cut away (so the section faces the
   * viewer); flip keeps that half instead. */
  function clipPlane() {
    if (S.axis < 0) return [0, 0, 0, 0];
    const z = DATA.methods[S.method].sections[S.axis].z[S.secIndex], n = [0, 0, 0];
    const eyeSide = eye()[S.axis] > z ? 1 : -1, s = S.flip ? -eyeSide : eyeSide;
    n[S.axis] = s;
    return n.concat([s * z]);
  }
  function draw() {
    resize();
    gl.viewport(0, 0, canvas.width, canvas.height);
    gl.clearColor(0.957, 0.949, 0.933, 1);
    gl.clearStencil(0);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT | gl.STENCIL_BUFFER_BIT);
    const vp = viewProj(), me = methods[S.method], clip = clipPlane(), E = eye();
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LEQUAL);
    gl.disable(gl.CULL_FACE);
    const ghost = S.ghost && !S.flat;
    if (ghost) { gl.enable(gl.BLEND); gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA); gl.depthMask(false); }
    else gl.disable(gl.BLEND);
    if (!S.hideParts) {
      gl.useProgram(P_SOLID.p);
      gl.uniformMatrix4fv(P_SOLID.u.u_vp, false, vp);
      gl.uniform3fv(P_SOLID.u.u_eye, E);
      gl.uniform4fv(P_SOLID.u.u_clip, clip);
      gl.uniform1i(P_SOLID.u.u_flat, S.flat ? 1 : 0);
      gl.uniform1f(P_SOLID.u.u_alpha, ghost ? 0.28 : 1);
      for (let i = 0; i < NP; i++) {
        if (!S.visible[i]) continue;
        gl.uniformMatrix4fv(P_SOLID.u.u_model, false, partMatrix(i));
        gl.uniform3fv(P_SOLID.u.u_color, S.colors[i]);
        drawIt(me.meshes[i], gl.TRIANGLES);
      }
    }
    gl.depthMask(true);
    gl.disable(gl.BLEND);
    if (S.axis >= 0 && !S.hideParts) drawSection(me, vp);
    if (S.paths && !S.flat) {
      gl.disable(gl.DEPTH_TEST);
      for (let i = 0; i < NP; i++) if (S.visible[i]) { useFlat(vp, partMatrix(i), [0.1, 0.1, 0.1, 1]); drawIt(me.pathLines[i], gl.LINES); }
    }
    drawRegions(me, vp);
  }
  function drawSection(me, vp) {
    for (let i = 0; i < NP; i++) {
      if (!S.visible[i]) continue;
      const sec = sectionOf(me, S.axis, S.secIndex, i), M = partMatrix(i);
      const c = S.colors[i].map((x) => x * 0.8);
      stencilFill(sec.fill, vp, M, c.concat([1]), true);
      if (S.flat) continue;
      gl.enable(gl.DEPTH_TEST);
      useFlat(vp, M, [0.15, 0.12, 0.1, 1]);
      drawIt(sec.line, gl.LINES);
      gl.disable(gl.DEPTH_TEST);
      useFlat(vp, M, [0.05, 0.05, 0.05, 1]);
      drawIt(sec.path, gl.LINES);
    }
  }
  /* Overlap (red) and gap (blue) drawn over the parts, translucent: they lie inside or
   * between the parts, so a depth test against them would hide them. Only in the
   * assembled state (they are properties of the assembled joint). */
  function drawRegions(me, vp) {
    if (S.key !== 0 || S.explode !== 0) return;
    gl.disable(gl.DEPTH_TEST);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    const id = M4.ident(), clip = clipPlane();
    const show = [[S.overlap, me.overlap, [0.9, 0.15, 0.15]], [S.gap, me.gap, [0.1, 0.2, 0.95]]];
    for (const [on, r, c] of show) {
      if (!on) continue;
      const a = S.flat ? 1 : 0.4;
      useFlat(vp, id, c.concat([a]), clip);
      drawIt(r.walls, gl.TRIANGLES);
      for (const cap of r.caps) stencilFill(cap, vp, id, c.concat([a]), false, clip);
    }
    gl.disable(gl.BLEND);
    gl.enable(gl.DEPTH_TEST);
  }

  /* ---------------------------------------------------------------- panel */
  const fmt = (v, d) => (v === null || v === undefined ? '–' : Number(v).toFixed(d === undefined ? 1 : d));
  const yesno = (b) => '<span class="' + (b ? 'mg-yes">yes' : 'mg-no">no') + '</span>';
  const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' }[c]));
  function panel() {
    const m = DATA.methods[S.method], x = m.metrics;
    let h = '<h2>' + esc(m.name) + ' at r = ' + fmt(DATA.radius, 3) + ' mm</h2><table class="mg-table">' +
      '<tr><td>V = overlap + gap</td><td class="mg-n">' + fmt(x.V) + ' mm³</td></tr>' +
      '<tr><td>&nbsp;&nbsp;overlap</td><td class="mg-n">' + fmt(x.overlap) + ' mm³</td></tr>' +
      '<tr><td>&nbsp;&nbsp;gap</td><td class="mg-n">' + fmt(x.gap) + ' mm³</td></tr>' +
      '<tr><td>D (deviation from design)</td><td class="mg-n">' + fmt(x.D) + ' mm³</td></tr>' +
      '<tr><td>millable</td><td class="mg-n">' + yesno(x.millable) + '</td></tr>' +
      '<tr><td>coupled (V &lt; ' + fmt(x.tau, 0) + ')</td><td class="mg-n">' + yesno(x.coupled) + '</td></tr></table>';
    h += '<h2>Cuts</h2><table class="mg-table"><tr><th>part</th><th>cut</th><th>millable</th><th>dev mm</th></tr>';
    for (const c of m.cuts)
      h += '<tr><td>' + esc(DATA.parts[c.part].name) + '</td><td>' + esc(c.name) + '</td><td>' + yesno(c.millable) +
        '</td><td class="mg-n">' + fmt(c.dev, 3) + '</td></tr>';
    h += '</table><h2>Setups per part</h2><table class="mg-table">';
    m.setups.forEach((n, i) => { h += '<tr><td>' + esc(DATA.parts[i].name) + '</td><td class="mg-n">' + n + '</td></tr>'; });
    $('mg-metrics').innerHTML = h + '</table>';
    document.querySelectorAll('#mg-methods button').forEach((b, k) => {
      b.classList.toggle('mg-on', k === S.method); b.setAttribute('aria-checked', k === S.method ? 'true' : 'false');
    });
  }
  function buildPanel() {
    $('mg-title').textContent = DATA.title;
    document.title = DATA.title + ' — migumi view';
    DATA.methods.forEach((m, k) => {
      const b = document.createElement('button');
      b.type = 'button'; b.textContent = m.name; b.setAttribute('role', 'radio');
      b.title = 'method ' + m.name + (k < 9 ? ' (' + (k + 1) + ')' : '');
      b.addEventListener('click', () => setMethod(k));
      $('mg-methods').appendChild(b);
    });
    DATA.parts.forEach((p, i) => {
      const row = document.createElement('div');
      row.className = 'mg-part';
      row.innerHTML = '<input type="checkbox" checked> <input type="color"> <span></span>';
      row.children[2].textContent = p.name;
      row.children[1].value = p.color;
      row.children[0].addEventListener('change', (e) => { S.visible[i] = e.target.checked; draw(); });
      row.children[1].addEventListener('input', (e) => { S.colors[i] = hexColor(e.target.value); draw(); });
      $('mg-parts').appendChild(row);
    });
    const st = $('mg-state');
    st.max = String(maxKey || 1); st.disabled = !maxKey;
    st.addEventListener('input', () => setState(Number(st.value)));
    $('mg-play').addEventListener('click', togglePlay);
    $('mg-explode').addEventListener('input', (e) => { S.explode = Number(e.target.value); draw(); });
    document.querySelectorAll('input[name=mg-axis]').forEach((r) =>
      r.addEventListener('change', () => setAxis(Number(r.value))));
    $('mg-flip').addEventListener('change', (e) => { S.flip = e.target.checked; draw(); });
    $('mg-section-pos').addEventListener('input', (e) => setSection(Number(e.target.value)));
    const bind = (id, k) => $(id).addEventListener('change', (e) => { S[k] = e.target.checked; draw(); });
    bind('mg-overlap', 'overlap'); bind('mg-gap', 'gap'); bind('mg-paths', 'paths'); bind('mg-ghost', 'ghost');
    $('mg-fit').addEventListener('click', fit);
    $('mg-viewcycle').addEventListener('click', cycleView);
    $('mg-helpbtn').addEventListener('click', () => { $('mg-help').hidden = !$('mg-help').hidden; });
  }
  function syncControls() {
    $('mg-state').value = String(S.key);
    $('mg-state-label').textContent = fmt(S.key, 2);
    $('mg-explode').value = String(S.explode);
    document.querySelectorAll('input[name=mg-axis]').forEach((r) => { r.checked = Number(r.value) === S.axis; });
    const pos = $('mg-section-pos');
    if (S.axis >= 0) {
      const z = DATA.methods[S.method].sections[S.axis].z;
      pos.max = String(z.length - 1); pos.value = String(S.secIndex); pos.disabled = false;
      $('mg-section-label').textContent = 'xyz'[S.axis] + ' = ' + fmt(z[S.secIndex], 1);
    } else { pos.disabled = true; $('mg-section-label').textContent = ''; }
    for (const [id, k] of [['mg-overlap', 'overlap'], ['mg-gap', 'gap'], ['mg-paths', 'paths'], ['mg-ghost', 'ghost'], ['mg-flip', 'flip']])
      $(id).checked = S[k];
  }
  function setMethod(k) { S.method = (k + methods.length) % methods.length; panel(); draw(); }
  function setState(key) { S.key = Math.max(0, Math.min(maxKey, key)); syncControls(); draw(); }
  function setAxis(a) {
    const z = a >= 0 ? DATA.methods[S.method].sections[a].z : [];
    S.axis = a; S.secIndex = Math.floor(z.length / 2); syncControls(); draw();
  }
  function setSection(k) {
    if (S.axis < 0) return;
    const n = DATA.methods[S.method].sections[S.axis].z.length;
    S.secIndex = Math.max(0, Math.min(n - 1, k)); syncControls(); draw();
  }
  function cycleView() { S.view = (S.view + 1) % VIEWS.length; [S.yaw, S.pitch] = VIEWS[S.view]; draw(); }
  function stepState(dir) {
    const keys = DATA.states.map((s) => s.key);
    const next = dir > 0 ? keys.find((k) => k > S.key + 1e-9) : keys.slice().reverse().find((k) => k < S.key - 1e-9);
    if (next !== undefined) setState(next);
  }
  let lastT = 0;
  function togglePlay() {
    if (!maxKey) return;
    S.playing = !S.playing;
    $('mg-play').innerHTML = S.playing ? '&#10074;&#10074;' : '&#9654;';
    if (S.playing) { lastT = performance.now(); requestAnimationFrame(tick); }
  }
  function tick(t) {
    if (!S.playing) return;
    const dt = Math.min(0.1, (t - lastT) / 1000);
    lastT = t;
    let k = S.key + S.playDir * dt * maxKey / 2.5;
    if (k >= maxKey) { k = maxKey; S.playDir = -1; } else if (k <= 0) { k = 0; S.playDir = 1; }
    setState(k);
    requestAnimationFrame(tick);
  }

  /* ---------------------------------------------------------------- input */
  let drag = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    canvas.setPointerCapture(e.pointerId);
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.button === 1 || e.shiftKey,
      section: e.altKey && S.axis >= 0, acc: 0 };
  });
  canvas.addEventListener('pointerup', () => { drag = null; });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.section) { /* alt-drag: the section plane, one position per 6 px */
      drag.acc += dx - dy;
      const steps = Math.trunc(drag.acc / 6);
      if (steps) { drag.acc -= 6 * steps; setSection(S.secIndex + steps); }
      return;
    }
    if (drag.pan) {
      const f = S.dist * Math.tan(FOV / 2) * 2 / Math.max(1, canvas.clientHeight);
      const fwd = norm(sub(S.target, eye())), right = norm(cross(fwd, [0, 0, 1])), up = cross(right, fwd);
      S.target = add(S.target, add(scale(right, -dx * f), scale(up, dy * f)));
    } else {
      S.yaw -= dx * 0.01;
      S.pitch = Math.max(-1.55, Math.min(1.55, S.pitch + dy * 0.01));
    }
    draw();
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    S.dist *= Math.exp(e.deltaY * 0.0015);
    draw();
  }, { passive: false });
  window.addEventListener('keydown', (e) => {
    if (e.ctrlKey || e.metaKey || e.altKey || (e.target && e.target.tagName === 'INPUT' && e.target.type !== 'range' && e.target.type !== 'checkbox' && e.target.type !== 'radio')) return;
    const k = e.key;
    const axisKey = { x: 0, y: 1, z: 2 }[k];
    if (k >= '1' && k <= '9' && Number(k) <= methods.length) setMethod(Number(k) - 1);
    else if (k === 'm') setMethod(S.method + 1);
    else if (k === 'M') setMethod(S.method - 1);
    else if (k === 'f') fit();
    else if (k === 'v') cycleView();
    else if (k === ' ') togglePlay();
    else if (k === '[') stepState(-1);
    else if (k === ']') stepState(1);
    else if (k === 'e') { S.explode = S.explode > 0 ? 0 : 1; syncControls(); draw(); }
    else if (axisKey !== undefined) setAxis(S.axis === axisKey ? -1 : axisKey);
    else if (k === 'ArrowLeft' || k === ',') setSection(S.secIndex - 1);
    else if (k === 'ArrowRight' || k === '.') setSection(S.secIndex + 1);
    else if (k === 'b') { S.flip = !S.flip; syncControls(); draw(); }
    else if (k === 'o' || k === 'g' || k === 'p' || k === 'h') {
      const name = { o: 'overlap', g: 'gap', p: 'paths', h: 'ghost' }[k];
      S[name] = !S[name]; syncControls(); draw();
    } else if (k === '?') $('mg-help').hidden = !$('mg-help').hidden;
    else return;
    e.preventDefault();
  });
  window.addEventListener('resize', () => draw());

  /* ---------------------------------------------------------------- start */
  function applyParams() {
    const m = params.get('method');
    if (m !== null) {
      const k = DATA.methods.findIndex((x) => x.name === m);
      S.method = k >= 0 ? k : Math.max(0, Math.min(methods.length - 1, Number(m) || 0));
    }
    if (params.get('state') !== null) S.key = Math.max(0, Math.min(maxKey, Number(params.get('state')) || 0));
    if (params.get('explode') !== null) S.explode = Number(params.get('explode')) || 0;
    const sec = params.get('section');
    if (sec && 'xyz'.includes(sec)) {
      S.axis = 'xyz'.indexOf(sec);
      const n = DATA.methods[S.method].sections[S.axis].z.length;
      S.secIndex = Math.max(0, Math.min(n - 1, Math.round((Number(params.get('pos') || 0.5)) * (n - 1))));
    }
    if (params.get('view') !== null) S.view = Number(params.get('view')) % VIEWS.length;
    [S.yaw, S.pitch] = VIEWS[S.view];
    if (params.get('yaw') !== null) S.yaw = Number(params.get('yaw'));
    if (params.get('pitch') !== null) S.pitch = Number(params.get('pitch'));
    for (const k of ['paths', 'ghost', 'overlap', 'gap'])
      if (params.get(k) !== null) S[k] = params.get(k) === '1';
    if (params.get('panel') === '0') $('mg-panel').hidden = true;
  }

  /* ---------------------------------------------------------------- self-test (?test=1) */
  function pixels() {
    const w = canvas.width, h = canvas.height, px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return px;
  }
  function countColour(px, c, tol) {
    const r = Math.round(c[0] * 255), g = Math.round(c[1] * 255), b = Math.round(c[2] * 255);
    let n = 0;
    for (let i = 0; i < px.length; i += 4)
      if (Math.abs(px[i] - r) <= tol && Math.abs(px[i + 1] - g) <= tol && Math.abs(px[i + 2] - b) <= tol) n++;
    return n;
  }
  function differ(a, b) {
    let n = 0;
    for (let i = 0; i < a.length; i += 4)
      if (Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 24) n++;
    return n;
  }
  function runTest() {
    const saved = Object.assign({}, S);
    const res = { webgl: true, renderer: gl.getParameter(gl.RENDERER), width: canvas.width, height: canvas.height,
      parts: NP, methods: DATA.methods.map((m) => m.name), states: DATA.states.length };
    S.flat = true; S.overlap = false; S.gap = false; S.key = 0; S.explode = 0; S.axis = -1; S.method = 0;
    fit();
    const base = pixels(), bg = [0.957, 0.949, 0.933], total = base.length / 4;
    res.background = countColour(base, bg, 2);
    res.covered = total - res.background;
    res.partPixels = S.colors.map((c) => countColour(base, c, 2));
    /* the assembly slider: the last state */
    S.key = maxKey; draw();
    res.stateChanged = differ(base, pixels());
    S.key = 0;
    /* overlay per method: overlap (red) and gap (blue) pixels, parts hidden */
    S.hideParts = true; S.overlap = true; S.gap = true;
    res.overlay = DATA.methods.map((m, k) => {
      S.method = k; draw();
      const px = pixels();
      return { overlap: countColour(px, [0.9, 0.15, 0.15], 2), gap: countColour(px, [0.1, 0.2, 0.95], 2), px };
    });
    res.overlayChanged = res.overlay.length > 1 ? differ(res.overlay[0].px, res.overlay[1].px) : 0;
    res.overlay.forEach((o) => delete o.px);
    /* the section plane through the middle, parts shown */
    S.hideParts = false; S.overlap = false; S.gap = false; S.method = 0;
    draw();
    const full = pixels();
    S.axis = 2; S.secIndex = Math.floor(DATA.methods[0].sections[2].z.length / 2); draw();
    res.sectionChanged = differ(full, pixels());
    /* keyboard shortcuts reach the state */
    Object.assign(S, saved);
    const key = (k) => window.dispatchEvent(new KeyboardEvent('keydown', { key: k }));
    const before = { method: S.method, axis: S.axis, explode: S.explode, overlap: S.overlap };
    key('m'); key('z'); key('e'); key('o');
    res.keys = { method: S.method !== before.method || methods.length === 1, axis: S.axis === (before.axis === 2 ? -1 : 2),
      explode: S.explode !== before.explode, overlap: S.overlap !== before.overlap };
    Object.assign(S, saved);
    syncControls();
    panel();
    draw();
    res.resources = performance.getEntriesByType('resource').map((r) => r.name);
    finishTest(res);
  }
  function finishTest(res) {
    if (!params.get('test')) return;
    res.errors = errors.slice();
    const out = $('mg-test-result');
    out.textContent = JSON.stringify(res);
    out.hidden = false;
  }

  buildPanel();
  applyParams();
  syncControls();
  panel();
  resize();
  fit();
  if (params.get('test')) {
    try { runTest(); } catch (e) { errors.push('test: ' + (e && e.stack ? e.stack : e)); finishTest({ webgl: true }); }
  }
})();
