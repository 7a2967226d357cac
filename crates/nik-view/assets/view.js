// nik's arm viewer (crates/nik-view/assets/view.js), written for nik and
// embedded by nik-view into every view.html. It reads the scene JSON of
// the page (crates/nik-view/src/scene.rs: the arm's points at every step
// from nik's FK, the target path, the world's obstacles) and draws it with
// Canvas 2-D and its own orbit camera: a static layer (floor, target path,
// obstacles) and a trail layer (the tool's path so far) are cached and
// redrawn only when the camera moves; each frame draws the arms on top.
// window.nikView exposes play, pause, seek and the projection for tests.
(function () {
  'use strict';
  const scene = JSON.parse(document.getElementById('nik-scene').textContent);
  const canvas = document.getElementById('nik-canvas');
  const ctx = canvas.getContext('2d');
  const dof = scene.robot.dof;
  const per = dof + 2;
  const tracks = scene.tracks;
  const colours = ['#ff9d2e', '#4fc3f7', '#b388ff', '#81c784', '#f06292', '#fff176'];
  const fov = 40 * Math.PI / 180;
  const radius = Math.max(scene.bounds.radius, 1e-3);
  // In front of the arm (on the line from the base through the scene's
  // centre), turned a little, slightly from above.
  const c0 = scene.bounds.center;
  const cam = {
    az: (Math.hypot(c0[0], c0[1]) > 1e-6 ? Math.atan2(c0[1], c0[0]) : 0) + 0.45,
    el: 0.38,
    dist: 1.25 * radius / Math.sin(fov / 2),
    target: scene.bounds.center.slice(),
  };
  let W = 0, H = 0, F = 1, dpr = 1;
  let basis = null;
  let sel = 0;
  let time = 0;
  let playing = false;
  let speed = 1;
  let ghosts = true;
  let arms = true;
  let frames = 0;
  let lastTs = null;
  let staticDirty = true;
  let trailDrawn = -1;
  const staticLayer = document.createElement('canvas');
  const trailLayer = document.createElement('canvas');
  const sctx = staticLayer.getContext('2d');
  const tctx = trailLayer.getContext('2d');

  const el = (id) => document.getElementById(id);
  const playBtn = el('nik-play');
  const slider = el('nik-slider');
  const readout = el('nik-readout');

  // ---- camera -----------------------------------------------------------
  function updateBasis() {
    const ca = Math.cos(cam.az), sa = Math.sin(cam.az);
    const ce = Math.cos(cam.el), se = Math.sin(cam.el);
    const back = [ce * ca, ce * sa, se];
    basis = {
      pos: [cam.target[0] + cam.dist * back[0], cam.target[1] + cam.dist * back[1],
        cam.target[2] + cam.dist * back[2]],
      right: [-sa, ca, 0],
      up: [-se * ca, -se * sa, ce],
      back: back,
    };
  }
  // World point -> [x, y, depth] in CSS pixels; depth <= near: behind.
  function proj(x, y, z) {
    const dx = x - basis.pos[0], dy = y - basis.pos[1], dz = z - basis.pos[2];
    const d = -(dx * basis.back[0] + dy * basis.back[1] + dz * basis.back[2]);
    const rx = dx * basis.right[0] + dy * basis.right[1];
    const uy = dx * basis.up[0] + dy * basis.up[1] + dz * basis.up[2];
    const s = F / Math.max(d, 1e-9);
    return [W / 2 + rx * s, H / 2 - uy * s, d];
  }
  const near = () => cam.dist * 0.02;

  function resize() {
    dpr = window.devicePixelRatio || 1;
    W = Math.max(1, canvas.clientWidth || window.innerWidth);
    H = Math.max(1, canvas.clientHeight || window.innerHeight);
    for (const c of [canvas, staticLayer, trailLayer]) {
      c.width = Math.round(W * dpr);
      c.height = Math.round(H * dpr);
    }
    F = 0.5 * Math.min(W, H) / Math.tan(fov / 2);
    invalidate();
  }
  function invalidate() {
    updateBasis();
    staticDirty = true;
    trailDrawn = -1;
  }

  // ---- data access -------------------------------------------------------
  const track = () => tracks[sel];
  function stepAt(tr, t) {
    const ts = tr.t;
    let lo = 0, hi = ts.length - 1;
    if (t <= ts[0]) return 0;
    if (t >= ts[hi]) return hi;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid; else hi = mid;
    }
    return lo;
  }
  function point(tr, s, i) {
    const at = (s * per + i) * 3;
    return [tr.points[at], tr.points[at + 1], tr.points[at + 2]];
  }
  const endTime = () => track().t[track().t.length - 1];

  // ---- drawing -----------------------------------------------------------
  function polyline(c, pts, n, from, to) {
    // pts: flat xyz with stride `n` floats between points.
    let open = false;
    c.beginPath();
    for (let s = from; s <= to; s++) {
      const a = s * n;
      const p = proj(pts[a], pts[a + 1], pts[a + 2]);
      if (p[2] <= near()) { open = false; continue; }
      if (open) c.lineTo(p[0], p[1]); else { c.moveTo(p[0], p[1]); open = true; }
    }
    c.stroke();
  }

  function drawGrid(c) {
    const step = Math.pow(10, Math.floor(Math.log10(radius / 2)));
    const half = Math.ceil(1.6 * radius / step) * step;
    const cx = Math.round(cam.target[0] / step) * step;
    const cy = Math.round(cam.target[1] / step) * step;
    c.lineWidth = 1;
    c.strokeStyle = 'rgba(140, 155, 175, 0.18)';
    c.beginPath();
    for (let v = -half; v <= half + 1e-12; v += step) {
      for (const [a, b] of [[[cx + v, cy - half], [cx + v, cy + half]],
        [[cx - half, cy + v], [cx + half, cy + v]]]) {
        const p = proj(a[0], a[1], 0), q = proj(b[0], b[1], 0);
        if (p[2] > near() && q[2] > near()) { c.moveTo(p[0], p[1]); c.lineTo(q[0], q[1]); }
      }
    }
    c.stroke();
    // Base frame axes: x red, y green, z blue.
    const L = step;
    [['#e57373', [L, 0, 0]], ['#81c784', [0, L, 0]], ['#64b5f6', [0, 0, L]]].forEach(([col, v]) => {
      const o = proj(0, 0, 0), e = proj(v[0], v[1], v[2]);
      if (o[2] > near() && e[2] > near()) {
        c.strokeStyle = col; c.lineWidth = 2;
        c.beginPath(); c.moveTo(o[0], o[1]); c.lineTo(e[0], e[1]); c.stroke();
      }
    });
  }

  function objectLines(o) {
    // Segments in the object's frame, then moved into the base frame.
    const segs = [];
    const ring = (r, z, n) => {
      for (let i = 0; i < n; i++) {
        const a = 2 * Math.PI * i / n, b = 2 * Math.PI * (i + 1) / n;
        segs.push([[r * Math.cos(a), r * Math.sin(a), z], [r * Math.cos(b), r * Math.sin(b), z]]);
      }
    };
    if (o.shape === 'box') {
      const [x, y, z] = o.size.map((v) => v / 2);
      const c = [];
      for (const i of [-1, 1]) for (const j of [-1, 1]) for (const k of [-1, 1]) c.push([i * x, j * y, k * z]);
      for (let a = 0; a < 8; a++) for (let b = a + 1; b < 8; b++) {
        const d = (a ^ b);
        if (d === 1 || d === 2 || d === 4) segs.push([c[a], c[b]]);
      }
    } else if (o.shape === 'sphere') {
      const r = o.radius;
      ring(r, 0, 32);
      for (let i = 0; i < 32; i++) {
        const a = 2 * Math.PI * i / 32, b = 2 * Math.PI * (i + 1) / 32;
        segs.push([[r * Math.cos(a), 0, r * Math.sin(a)], [r * Math.cos(b), 0, r * Math.sin(b)]]);
        segs.push([[0, r * Math.cos(a), r * Math.sin(a)], [0, r * Math.cos(b), r * Math.sin(b)]]);
      }
    } else if (o.shape === 'mesh' && o.triangles) {
      // Every edge of the triangles once.
      const V = o.vertices, T = o.triangles, seen = new Set();
      const at = (i) => [V[3 * i], V[3 * i + 1], V[3 * i + 2]];
      for (let j = 0; j < T.length; j += 3) {
        for (const [a, b] of [[T[j], T[j + 1]], [T[j + 1], T[j + 2]], [T[j + 2], T[j]]]) {
          const key = a < b ? a * 4294967296 + b : b * 4294967296 + a;
          if (!seen.has(key)) { seen.add(key); segs.push([at(a), at(b)]); }
        }
      }
    } else if (o.shape === 'cylinder') {
      const r = o.radius, h = o.length / 2;
      ring(r, -h, 32); ring(r, h, 32);
      for (let i = 0; i < 8; i++) {
        const a = 2 * Math.PI * i / 8;
        segs.push([[r * Math.cos(a), r * Math.sin(a), -h], [r * Math.cos(a), r * Math.sin(a), h]]);
      }
    }
    const R = o.rotation, t = o.position;
    const move = (p) => [0, 1, 2].map((i) => R[i][0] * p[0] + R[i][1] * p[1] + R[i][2] * p[2] + t[i]);
    return segs.map(([a, b]) => [move(a), move(b)]);
  }

  function drawStatic() {
    const c = sctx;
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    c.clearRect(0, 0, W, H);
    drawGrid(c);
    c.lineJoin = 'round';
    for (const o of scene.world) {
      c.strokeStyle = 'rgba(236, 112, 99, 0.75)';
      c.lineWidth = 1.3;
      c.beginPath();
      for (const [a, b] of objectLines(o)) {
        const p = proj(a[0], a[1], a[2]), q = proj(b[0], b[1], b[2]);
        if (p[2] > near() && q[2] > near()) { c.moveTo(p[0], p[1]); c.lineTo(q[0], q[1]); }
      }
      c.stroke();
    }
    if (scene.target.length >= 6) {
      c.strokeStyle = 'rgba(120, 200, 255, 0.55)';
      c.lineWidth = 1.2;
      c.setLineDash([5, 4]);
      polyline(c, scene.target, 3, 0, scene.target.length / 3 - 1);
      c.setLineDash([]);
    }
    staticDirty = false;
  }

  function drawTrail(upTo) {
    const tr = track();
    const c = tctx;
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    let from = trailDrawn;
    if (from < 0 || upTo < from) {
      c.clearRect(0, 0, W, H);
      from = 0;
    }
    if (upTo > from) {
      c.strokeStyle = colours[sel % colours.length];
      c.lineWidth = 2.2;
      c.lineJoin = 'round';
      c.lineCap = 'round';
      // Tool points are the last of each step's points.
      c.beginPath();
      let open = false;
      for (let s = from; s <= upTo; s++) {
        const a = (s * per + per - 1) * 3;
        const p = proj(tr.points[a], tr.points[a + 1], tr.points[a + 2]);
        if (p[2] <= near()) { open = false; continue; }
        if (open) c.lineTo(p[0], p[1]); else { c.moveTo(p[0], p[1]); open = true; }
      }
      c.stroke();
    }
    trailDrawn = upTo;
  }

  function limitProximity(j, q) {
    const info = scene.robot.joints[j];
    if (info.kind === 'continuous') return 1;
    const span = info.max - info.min;
    if (!(span > 0)) return 0;
    return Math.max(0, Math.min(q - info.min, info.max - q)) / span;
  }
  function proximityColour(p) {
    // 0 at a limit (red), >= 0.15 of the range away (green).
    const x = Math.min(1, p / 0.15);
    const r = Math.round(235 - 130 * x), g = Math.round(70 + 150 * x), b = Math.round(70 + 30 * x);
    return 'rgb(' + r + ',' + g + ',' + b + ')';
  }

  // ---- a URDF's visual geometry, carried by the chain frames -----------
  const visuals = scene.visuals || [];
  function quatMat(x, y, z, w) {
    return [
      [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ];
  }
  const nTris = visuals.reduce((n, v) => n + v.triangles.length / 3, 0);
  const triDepth = new Float64Array(nTris);
  const triShade = new Float64Array(nTris);
  const triXY = new Float64Array(nTris * 6);
  const triVis = new Uint16Array(nTris);
  const triOrder = new Uint32Array(nTris);
  function drawVisuals(tr, s) {
    let n = 0;
    const eye = basis.pos;
    visuals.forEach((v, vi) => {
      let R = [[1, 0, 0], [0, 1, 0], [0, 0, 1]], t = [0, 0, 0];
      if (v.frame >= 0) {
        const a = (s * dof + v.frame) * 7, f = tr.frames;
        t = [f[a], f[a + 1], f[a + 2]];
        R = quatMat(f[a + 3], f[a + 4], f[a + 5], f[a + 6]);
      }
      const m = v.vertices.length / 3;
      const W = new Float64Array(m * 3), P = new Float64Array(m * 3);
      for (let i = 0; i < m; i++) {
        const x = v.vertices[3 * i], y = v.vertices[3 * i + 1], z = v.vertices[3 * i + 2];
        for (let k = 0; k < 3; k++) W[3 * i + k] = R[k][0] * x + R[k][1] * y + R[k][2] * z + t[k];
        const p = proj(W[3 * i], W[3 * i + 1], W[3 * i + 2]);
        P[3 * i] = p[0]; P[3 * i + 1] = p[1]; P[3 * i + 2] = p[2];
      }
      const T = v.triangles;
      for (let j = 0; j < T.length; j += 3) {
        const a = T[j], b = T[j + 1], c = T[j + 2];
        const nr = near();
        if (P[3 * a + 2] <= nr || P[3 * b + 2] <= nr || P[3 * c + 2] <= nr) continue;
        const ux = W[3 * b] - W[3 * a], uy = W[3 * b + 1] - W[3 * a + 1], uz = W[3 * b + 2] - W[3 * a + 2];
        const vx = W[3 * c] - W[3 * a], vy = W[3 * c + 1] - W[3 * a + 1], vz = W[3 * c + 2] - W[3 * a + 2];
        const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
        const ex = eye[0] - W[3 * a], ey = eye[1] - W[3 * a + 1], ez = eye[2] - W[3 * a + 2];
        const len = Math.hypot(nx, ny, nz) * Math.hypot(ex, ey, ez);
        triShade[n] = len > 0 ? Math.abs(nx * ex + ny * ey + nz * ez) / len : 0;
        triDepth[n] = P[3 * a + 2] + P[3 * b + 2] + P[3 * c + 2];
        triXY.set([P[3 * a], P[3 * a + 1], P[3 * b], P[3 * b + 1], P[3 * c], P[3 * c + 1]], 6 * n);
        triVis[n] = vi;
        triOrder[n] = n;
        n++;
      }
    });
    const order = triOrder.subarray(0, n).sort((i, j) => triDepth[j] - triDepth[i]);
    // Shades in 24 steps: consecutive triangles (far to near) of one
    // shade are filled as one path, and a colour string is made once per
    // shade. Seams are hidden by growing each triangle by half a pixel.
    const levels = 24;
    const styles = visuals.map((v) => {
      const out = [];
      for (let l = 0; l <= levels; l++) {
        const k = 0.3 + 0.7 * l / levels;
        out.push('rgb(' + Math.round(255 * v.colour[0] * k) + ',' + Math.round(255 * v.colour[1] * k) +
          ',' + Math.round(255 * v.colour[2] * k) + ')');
      }
      return out;
    });
    let current = null;
    ctx.beginPath();
    for (const i of order) {
      const style = styles[triVis[i]][Math.round(triShade[i] * levels)];
      if (style !== current) {
        if (current !== null) ctx.fill();
        ctx.beginPath();
        ctx.fillStyle = style;
        current = style;
      }
      const o = 6 * i;
      const cx = (triXY[o] + triXY[o + 2] + triXY[o + 4]) / 3;
      const cy = (triXY[o + 1] + triXY[o + 3] + triXY[o + 5]) / 3;
      for (let k = 0; k < 3; k++) {
        const x = triXY[o + 2 * k], y = triXY[o + 2 * k + 1];
        const d = Math.hypot(x - cx, y - cy) || 1;
        const gx = x + 0.5 * (x - cx) / d, gy = y + 0.5 * (y - cy) / d;
        if (k === 0) ctx.moveTo(gx, gy); else ctx.lineTo(gx, gy);
      }
      ctx.closePath();
    }
    if (current !== null) ctx.fill();
  }

  function drawArm(tr, s, colour, ghost) {
    const meshes = !ghost && visuals.length > 0 && tr.frames;
    if (meshes) drawVisuals(tr, s);
    const pts = [];
    for (let i = 0; i < per; i++) {
      const p = point(tr, s, i);
      pts.push(proj(p[0], p[1], p[2]));
    }
    const linkW = 0.05 * radius;
    // Links, far first.
    const order = [];
    for (let i = 0; i + 1 < per; i++) order.push(i);
    order.sort((a, b) => (pts[b][2] + pts[b + 1][2]) - (pts[a][2] + pts[a + 1][2]));
    ctx.lineCap = 'round';
    for (const i of order) {
      const a = pts[i], b = pts[i + 1];
      if (a[2] <= near() || b[2] <= near()) continue;
      const w = meshes ? 2 : Math.max(1.5, linkW * F * 2 / (a[2] + b[2]));
      ctx.strokeStyle = ghost ? colour : '#9aa7b6';
      ctx.globalAlpha = ghost ? 0.35 : 1;
      ctx.lineWidth = ghost ? Math.max(1, w * 0.5) : w;
      ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
      if (!ghost && !meshes) {
        ctx.strokeStyle = '#d4dce6';
        ctx.lineWidth = Math.max(1, w * 0.35);
        ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
      }
    }
    ctx.globalAlpha = 1;
    if (ghost) return;
    // Joints, coloured by how close each is to its nearest limit.
    for (let j = 0; j < dof; j++) {
      const p = pts[j + 1];
      if (p[2] <= near()) continue;
      const q = tr.joints[s * dof + j];
      const r = meshes ? 4 : Math.max(3, 0.75 * linkW * F / p[2]);
      ctx.fillStyle = proximityColour(limitProximity(j, q));
      ctx.strokeStyle = '#11161c';
      ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.arc(p[0], p[1], r, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    }
    const b = pts[0];
    if (b[2] > near()) {
      const r = Math.max(4, linkW * F / b[2]);
      ctx.fillStyle = '#5d6b7b';
      ctx.fillRect(b[0] - r, b[1] - r * 0.6, 2 * r, 1.2 * r);
    }
    const tool = pts[per - 1];
    if (tool[2] > near()) {
      ctx.fillStyle = colour;
      ctx.beginPath(); ctx.arc(tool[0], tool[1], 4, 0, 2 * Math.PI); ctx.fill();
    }
  }

  const nameWidth = Math.min(20, Math.max(6, ...scene.robot.joints.map((j) => j.name.length)));
  function fmt(v, d) { return (v >= 0 ? ' ' : '') + v.toFixed(d); }
  function updateReadout(s) {
    const tr = track();
    const lines = [];
    lines.push('step ' + s + ' / ' + (tr.steps - 1) + '   t ' + tr.t[s].toFixed(3) + ' s');
    let stage = '';
    if (tr.stage && tr.stage.length) {
      const i = tr.stage[s];
      stage = '   stage ' + (i >= 0 ? tr.stage_names[i] : (s === 0 ? 'start (exact)' : 'none'));
    }
    lines.push('solver ' + tr.solver + stage);
    for (let j = 0; j < dof; j++) {
      const info = scene.robot.joints[j];
      const q = tr.joints[s * dof + j];
      const unit = info.kind === 'prismatic' ? ' m  ' : ' rad';
      const prox = info.kind === 'continuous' ? '' :
        '  limit ' + Math.round(100 * limitProximity(j, q)) + '% of range away';
      lines.push(info.name.slice(0, nameWidth).padEnd(nameWidth + 1) + fmt(q, 4) + unit + prox);
    }
    const tool = point(tr, s, per - 1);
    lines.push('tool  ' + tool.map((v) => fmt(v, 4)).join(' ') + ' m');
    if (tr.err_m) lines.push('position error    ' + (tr.err_m[s] * 1e3).toPrecision(3) + ' mm');
    if (tr.ori_rad) lines.push('orientation error ' + (tr.ori_rad[s] * 180 / Math.PI).toPrecision(3) + '°');
    readout.textContent = lines.join('\n');
  }

  function render() {
    const tr = track();
    const s = stepAt(tr, time);
    if (staticDirty) drawStatic();
    drawTrail(s);
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#15181d';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.drawImage(staticLayer, 0, 0);
    ctx.drawImage(trailLayer, 0, 0);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    if (tr.err_m && scene.target.length === 3 * tr.steps) {
      const k = s * 3;
      const p = proj(scene.target[k], scene.target[k + 1], scene.target[k + 2]);
      if (p[2] > near()) {
        ctx.strokeStyle = '#78c8ff'; ctx.lineWidth = 1.5;
        ctx.beginPath(); ctx.arc(p[0], p[1], 7, 0, 2 * Math.PI); ctx.stroke();
      }
    }
    if (ghosts && arms) {
      tracks.forEach((g, i) => {
        if (i !== sel) drawArm(g, stepAt(g, time), colours[i % colours.length], true);
      });
    }
    if (arms) drawArm(tr, s, colours[sel % colours.length], false);
    if (Number(slider.value) !== s) slider.value = String(s);
    updateReadout(s);
    frames++;
  }

  function tick(ts) {
    if (playing) {
      if (lastTs !== null) {
        time += speed * (ts - lastTs) / 1000;
        if (time > endTime()) time = 0;
      }
      lastTs = ts;
      render();
      requestAnimationFrame(tick);
    } else {
      lastTs = null;
    }
  }
  let pending = false;
  function redraw() {
    if (playing || pending) return;
    pending = true;
    requestAnimationFrame(() => { pending = false; render(); });
  }
  function play() {
    if (playing) return;
    playing = true;
    playBtn.textContent = 'Pause';
    if (time >= endTime()) time = 0;
    requestAnimationFrame(tick);
  }
  function pause() {
    playing = false;
    playBtn.textContent = 'Play';
    redraw();
  }
  function setStep(s) {
    const tr = track();
    s = Math.max(0, Math.min(tr.steps - 1, Math.round(s)));
    time = tr.t[s];
    redraw();
  }

  // ---- controls ----------------------------------------------------------
  const select = el('nik-solver');
  tracks.forEach((tr, i) => {
    const o = document.createElement('option');
    o.value = String(i);
    o.textContent = tr.solver;
    select.appendChild(o);
  });
  select.addEventListener('change', () => {
    sel = Number(select.value);
    slider.max = String(track().steps - 1);
    trailDrawn = -1;
    redraw();
  });
  slider.max = String(track().steps - 1);
  slider.addEventListener('input', () => setStep(Number(slider.value)));
  playBtn.addEventListener('click', () => (playing ? pause() : play()));
  el('nik-speed').addEventListener('change', (e) => { speed = Number(e.target.value); });
  el('nik-ghosts').addEventListener('change', (e) => { ghosts = e.target.checked; redraw(); });
  window.addEventListener('keydown', (e) => {
    if (e.code === 'Space' && e.target === document.body) {
      e.preventDefault();
      if (playing) pause(); else play();
    }
  });
  let drag = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('mousedown', (e) => {
    drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button !== 0 };
    canvas.style.cursor = 'grabbing';
  });
  window.addEventListener('mouseup', () => { drag = null; canvas.style.cursor = 'grab'; });
  window.addEventListener('mousemove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      const k = cam.dist / F;
      for (let i = 0; i < 3; i++) {
        cam.target[i] += -dx * k * basis.right[i] + dy * k * basis.up[i];
      }
    } else {
      cam.az -= dx * 0.008;
      cam.el = Math.max(-1.5, Math.min(1.5, cam.el + dy * 0.008));
    }
    invalidate();
    redraw();
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    cam.dist *= Math.exp(e.deltaY * 0.001);
    cam.dist = Math.max(radius * 0.05, Math.min(radius * 200, cam.dist));
    invalidate();
    redraw();
  }, { passive: false });
  window.addEventListener('resize', () => { resize(); redraw(); });

  resize();
  render();

  // ---- for tests and scripting ------------------------------------------
  window.nikView = {
    scene: scene,
    play: play,
    pause: pause,
    isPlaying: () => playing,
    setStep: setStep,
    step: () => stepAt(track(), time),
    steps: () => track().steps,
    select: (i) => { select.value = String(i); select.dispatchEvent(new Event('change')); },
    // World point (m, base frame) -> [x, y] in CSS pixels of the canvas,
    // or null behind the camera.
    project: (x, y, z) => { const p = proj(x, y, z); return p[2] > near() ? [p[0], p[1]] : null; },
    tool: (s) => point(track(), s, per - 1),
    frames: () => frames,
    // Hides (false) or shows the arms, e.g. to see the whole trail.
    showArms: (on) => { arms = !!on; redraw(); },
    camera: cam,
    // Turns the camera by `dAz` rad about z (the layers are redrawn).
    orbit: (dAz) => { cam.az += dAz; invalidate(); redraw(); },
    render: render,
  };
})();
