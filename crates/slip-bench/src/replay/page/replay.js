// The replay page of `slip-bench replay` (issue 14). The data is the JSON document in
// #replay-data (format slip-bench-replay/1, docs/replay.md); the 3-D view is three.js, whose
// vendored modules are embedded as text and loaded as blob: modules, so that the page works
// from file:// with no network.
const $ = (id) => document.getElementById(id);

function moduleUrl(id, rewrites) {
  let src = $(id).textContent;
  for (const [from, to] of rewrites) {
    if (!src.includes(from)) throw new Error(`replay: the embedded ${id} has no import ${from}`);
    src = src.split(from).join(JSON.stringify(to));
  }
  return URL.createObjectURL(new Blob([src], { type: 'text/javascript' }));
}
const coreUrl = moduleUrl('three-core', []);
const threeUrl = moduleUrl('three-module', [['"./three.core.min.js"', coreUrl]]);
const orbitUrl = moduleUrl('three-orbit', [["'three'", threeUrl]]);
const THREE = await import(threeUrl);
const { OrbitControls } = await import(orbitUrl);

const DATA = JSON.parse($('replay-data').textContent);

/** Colours of the page; pads are unlit, so their pixels are exactly these. */
const COLORS = {
  stance: '#2ca02c',
  swing: '#3d7be0',
  slipping: '#e6194b',
  lost: '#111111',
  force: '#f2a900',
  coneTrue: '#ff7f0e',
  coneBelieved: '#1f9bd1',
  comPlanned: '#00a6a6',
  comAchieved: '#8e3ccb',
  panel: '#d9d3c5',
  panelEdge: '#8a8170',
  link: '#7b8591',
  base: '#56606b',
  background: '#eef1f4',
};
const PHASE_COLORS = {
  hold: '#c9ced6',
  'full-support': '#9ecae1',
  'pre-swing': '#fdd0a2',
  swing: '#fd8d3c',
  'post-swing': '#a1d99b',
};
const EVENT_COLORS = {
  'step-completed': '#1b7a1b',
  replan: '#6a3d9a',
  'accepted-estimate': '#1f78b4',
  'contact-loss': '#d7191c',
  fall: '#000000',
  'early-touchdown': '#b15928',
  'plan-infeasible': '#ff7f00',
};
/** Force drawing scale, m per N. */
const FORCE_SCALE = 0.002;
/** Cones are drawn up to this surface reaction, N. */
const CONE_TOP = 50;

const runs = DATA.runs;
const robot = DATA.robot;
const feetNames = robot.pads.map((p) => p.foot);
const poor = DATA.poor_foot;
const duration = Math.max(0, ...runs.map((r) => r.t[r.t.length - 1] ?? 0));

/** Index of the last `ts[i] <= t` (0 before the first). */
function lastAtOrBefore(ts, t) {
  if (ts.length === 0 || t < ts[0]) return 0;
  let lo = 0;
  let hi = ts.length - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (ts[mid] <= t) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}
const stepAt = (track, t) => track.v[lastAtOrBefore(track.t, t)];

// ---------------------------------------------------------------------------------------------
// Shared geometry and materials.
const Y = new THREE.Vector3(0, 1, 0);
const coneGeometry = new THREE.ConeGeometry(1, 1, 48, 1, true).rotateX(-Math.PI / 2).translate(0, 0, 0.5);
const shaftGeometry = new THREE.CylinderGeometry(1, 1, 1, 12).translate(0, 0.5, 0);
const headGeometry = new THREE.ConeGeometry(1, 1, 16).translate(0, 0.5, 0);
const markerGeometry = new THREE.SphereGeometry(0.009, 20, 12);
const mat = {
  panel: new THREE.MeshStandardMaterial({
    color: COLORS.panel, side: THREE.DoubleSide, roughness: 0.9, polygonOffset: true,
    polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  }),
  panelEdge: new THREE.LineBasicMaterial({ color: COLORS.panelEdge }),
  link: new THREE.MeshStandardMaterial({ color: COLORS.link, roughness: 0.55, metalness: 0.1 }),
  base: new THREE.MeshStandardMaterial({ color: COLORS.base, roughness: 0.6, metalness: 0.1 }),
  coneTrue: new THREE.MeshStandardMaterial({
    color: COLORS.coneTrue, transparent: true, opacity: 0.22, depthWrite: false, side: THREE.DoubleSide,
  }),
  coneBelieved: new THREE.MeshStandardMaterial({
    color: COLORS.coneBelieved, transparent: true, opacity: 0.22, depthWrite: false, side: THREE.DoubleSide,
  }),
  force: new THREE.MeshStandardMaterial({ color: COLORS.force, roughness: 0.4 }),
  comPlannedMarker: new THREE.MeshBasicMaterial({ color: COLORS.comPlanned, depthTest: false }),
  comAchievedMarker: new THREE.MeshBasicMaterial({ color: COLORS.comAchieved, depthTest: false }),
};

function shapeMesh(shape, role) {
  const material = shape.color
    ? new THREE.MeshStandardMaterial({ color: new THREE.Color().setRGB(...shape.color.slice(0, 3), THREE.SRGBColorSpace), opacity: shape.color[3], transparent: shape.color[3] < 1 })
    : role === 'base' ? mat.base : mat.link;
  let mesh;
  if (shape.kind === 'capsule') {
    const a = new THREE.Vector3(...shape.from);
    const b = new THREE.Vector3(...shape.to);
    const d = b.clone().sub(a);
    mesh = new THREE.Mesh(new THREE.CapsuleGeometry(shape.radius, d.length(), 6, 16), material);
    mesh.position.copy(a).add(b).multiplyScalar(0.5);
    mesh.quaternion.setFromUnitVectors(Y, d.normalize());
    return mesh;
  }
  if (shape.kind === 'box') mesh = new THREE.Mesh(new THREE.BoxGeometry(...shape.size), material);
  else if (shape.kind === 'sphere') mesh = new THREE.Mesh(new THREE.SphereGeometry(shape.radius, 24, 16), material);
  else if (shape.kind === 'cylinder') {
    // URDF cylinders run along z, three.js cylinders along y.
    const g = new THREE.CylinderGeometry(shape.radius, shape.radius, shape.length, 24).rotateX(Math.PI / 2);
    mesh = new THREE.Mesh(g, material);
  } else throw new Error(`replay: unknown shape kind ${shape.kind}`);
  mesh.position.set(...shape.pose.position);
  mesh.quaternion.set(...shape.pose.quaternion);
  return mesh;
}

/** A CoM path as a thin tube: one instanced cylinder per sample interval (instance k joins
 * samples k and k + 1; `count` shows the path up to a sample). */
function comPath(flat, material) {
  const n = flat.length / 3;
  const mesh = new THREE.InstancedMesh(shaftGeometry, material, Math.max(1, n - 1));
  const a = new THREE.Vector3();
  const b = new THREE.Vector3();
  const m = new THREE.Matrix4();
  const q = new THREE.Quaternion();
  const s = new THREE.Vector3();
  for (let k = 0; k + 1 < n; k++) {
    const ok = [0, 1, 2].every((j) => flat[3 * k + j] !== null && flat[3 * k + 3 + j] !== null);
    if (ok) {
      a.set(flat[3 * k], flat[3 * k + 1], flat[3 * k + 2]);
      b.set(flat[3 * k + 3], flat[3 * k + 4], flat[3 * k + 5]);
    }
    const d = b.clone().sub(a);
    const len = ok ? d.length() : 0;
    if (len > 1e-9) q.setFromUnitVectors(Y, d.divideScalar(len));
    else q.identity();
    s.set(ok ? 0.0022 : 0, len, ok ? 0.0022 : 0);
    mesh.setMatrixAt(k, m.compose(a, q, s));
  }
  mesh.instanceMatrix.needsUpdate = true;
  mesh.frustumCulled = false;
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// One view per run: its own scene (panels, robot, cones, arrows, CoM), animation and state.
function makeView(run) {
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(COLORS.background);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8f93, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(2, -1.5, 4);
  scene.add(sun);
  for (const p of DATA.scene.panels) {
    const geom = new THREE.PlaneGeometry(2 * p.half_extents[0], 2 * p.half_extents[1]);
    const mesh = new THREE.Mesh(geom, mat.panel);
    const basis = new THREE.Matrix4().makeBasis(
      new THREE.Vector3(...p.x_axis), new THREE.Vector3(...p.y_axis), new THREE.Vector3(...p.normal));
    mesh.quaternion.setFromRotationMatrix(basis);
    mesh.position.set(...p.center);
    mesh.name = p.name;
    mesh.userData.kind = 'panel';
    const edges = new THREE.LineSegments(new THREE.EdgesGeometry(geom), mat.panelEdge);
    edges.userData.kind = 'panel-edge';
    mesh.add(edges);
    scene.add(mesh);
  }
  const root = new THREE.Group();
  root.name = 'robot';
  scene.add(root);
  const bodies = robot.bodies.map((b, i) => {
    const g = new THREE.Group();
    g.name = `body${i}`;
    g.userData.kind = b.role;
    g.userData.link = b.name;
    for (const s of b.shapes) {
      const m = shapeMesh(s, b.role);
      m.userData.kind = 'shape';
      g.add(m);
    }
    root.add(g);
    return g;
  });
  const pads = robot.pads.map((pad) => {
    const group = new THREE.Group();
    group.position.set(...pad.placement.position);
    group.quaternion.set(...pad.placement.quaternion);
    bodies[pad.body].add(group);
    const diskMaterial = new THREE.MeshBasicMaterial({
      color: COLORS.stance, side: THREE.DoubleSide, transparent: true, opacity: 1,
    });
    const disk = new THREE.Mesh(new THREE.CircleGeometry(pad.radius, 48), diskMaterial);
    // Slightly off the surface, and drawn after the translucent cones so its colour stays exact.
    disk.position.z = 0.0008;
    disk.renderOrder = 10;
    disk.userData.kind = 'pad';
    disk.userData.foot = pad.foot;
    group.add(disk);
    const coneTrue = new THREE.Mesh(coneGeometry, mat.coneTrue);
    const coneBelieved = new THREE.Mesh(coneGeometry, mat.coneBelieved);
    coneTrue.userData.kind = 'cone';
    coneBelieved.userData.kind = 'cone';
    group.add(coneTrue, coneBelieved);
    const arrow = new THREE.Group();
    const shaft = new THREE.Mesh(shaftGeometry, mat.force);
    const head = new THREE.Mesh(headGeometry, mat.force);
    arrow.add(shaft, head);
    arrow.userData.kind = 'force';
    group.add(arrow);
    return { pad, group, disk, coneTrue, coneBelieved, arrow, shaft, head };
  });
  const planned = comPath(run.com_ref, mat.comPlannedMarker);
  const achieved = comPath(run.com, mat.comAchievedMarker);
  const plannedMarker = new THREE.Mesh(markerGeometry, mat.comPlannedMarker);
  const achievedMarker = new THREE.Mesh(markerGeometry, mat.comAchievedMarker);
  // Drawn through the base box, which contains the CoM.
  for (const o of [planned, achieved, plannedMarker, achievedMarker]) {
    o.userData.kind = 'com';
    o.renderOrder = 5;
    scene.add(o);
  }
  const tracks = [];
  run.bodies.forEach((bt, i) => {
    tracks.push(new THREE.VectorKeyframeTrack(`body${i}.position`, run.t, bt.p));
    tracks.push(new THREE.QuaternionKeyframeTrack(`body${i}.quaternion`, run.t, bt.q));
  });
  const clip = new THREE.AnimationClip(run.controller, -1, tracks);
  const mixer = new THREE.AnimationMixer(root);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  action.paused = true;
  return { run, scene, root, bodies, pads, planned, achieved, plannedMarker, achievedMarker, mixer, action, clip };
}

const views = runs.map(makeView);
const show = { cones: true, forces: true, com: true };

/** The state of run `run` at time `t` (the latest sample at or before `t`). */
function stateOf(run, t) {
  const i = lastAtOrBefore(run.t, t);
  const phaseIdx = Math.max(0, run.phases.findLastIndex((p) => p.t0 <= t));
  const phase = run.phases[phaseIdx] ?? { phase: '', foot: '' };
  const feet = {};
  run.feet.forEach((f) => {
    const fx = f.force[3 * i];
    const fy = f.force[3 * i + 1];
    const fz = f.force[3 * i + 2];
    feet[f.foot] = {
      state: stepAt(f.state, t),
      slip: f.slip[i],
      force: [fx, fy, fz],
      mu_believed: stepAt(f.mu_believed, t),
      mu_true: stepAt(f.mu_true, t),
      f_m_believed: stepAt(f.f_m_believed, t),
      f_m_true: stepAt(f.f_m_true, t),
    };
  });
  const steps = run.events.filter((e) => e.event === 'step-completed' && e.t <= t).length;
  return { t, sample: i, sample_t: run.t[i], controller: run.controller, phase: phase.phase, moving: phase.foot, steps, feet };
}

function applyView(view, t) {
  const run = view.run;
  view.action.time = Math.min(Math.max(t, 0), view.clip.duration);
  view.mixer.update(0);
  const st = stateOf(run, t);
  for (const p of view.pads) {
    const f = st.feet[p.pad.foot];
    if (!f) continue;
    p.disk.material.color.set(COLORS[f.state] ?? COLORS.lost);
    const inContact = f.state !== 'swing';
    const H = FORCE_SCALE * CONE_TOP;
    const muT = f.mu_true ?? 0;
    const muB = f.mu_believed ?? 0;
    const fmT = f.f_m_true ?? 0;
    const fmB = f.f_m_believed ?? 0;
    // Force space at FORCE_SCALE: the arrow is the surface reaction f + f_m,true z_C; the true
    // cone |f_t| <= mu (f_z + f_m) has its apex at the pad, the believed one at
    // FORCE_SCALE (f_m,true - f_m,believed) along z_C.
    p.coneTrue.visible = show.cones && inContact && muT > 0;
    p.coneTrue.scale.set(muT * H, muT * H, H);
    const z0 = FORCE_SCALE * (fmT - fmB);
    const hB = H - z0;
    p.coneBelieved.visible = show.cones && inContact && muB > 0 && hB > 0;
    p.coneBelieved.position.z = z0;
    p.coneBelieved.scale.set(muB * hB, muB * hB, Math.max(hB, 1e-6));
    const [fx, fy, fz] = f.force;
    const a = new THREE.Vector3(fx ?? 0, fy ?? 0, (fz ?? 0) + fmT).multiplyScalar(FORCE_SCALE);
    const len = a.length();
    p.arrow.visible = show.forces && inContact && fx !== null && len > 0.002;
    if (p.arrow.visible) {
      const headLen = Math.min(0.022, 0.5 * len);
      p.arrow.quaternion.setFromUnitVectors(Y, a.clone().divideScalar(len));
      p.shaft.scale.set(0.0035, len - headLen, 0.0035);
      p.head.scale.set(0.009, headLen, 0.009);
      p.head.position.y = len - headLen;
    }
  }
  const i = st.sample;
  const at = (flat) => (flat[3 * i] === null ? null : new THREE.Vector3(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]));
  const cp = at(run.com_ref);
  const ca = at(run.com);
  view.planned.visible = show.com;
  view.achieved.visible = show.com;
  view.achieved.count = Math.min(i, run.t.length - 1);
  view.plannedMarker.visible = show.com && cp !== null;
  view.achievedMarker.visible = show.com && ca !== null;
  if (cp) view.plannedMarker.position.copy(cp);
  if (ca) view.achievedMarker.position.copy(ca);
  return st;
}

// ---------------------------------------------------------------------------------------------
// Renderer, camera, layout.
const canvas = $('canvas');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.outputColorSpace = THREE.SRGBColorSpace;
renderer.setScissorTest(true);
const camera = new THREE.PerspectiveCamera(38, 1, 0.01, 50);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = false;

const ui = { t: 0, playing: false, speed: 1, selected: 0, layout: 'single' };

function frameCamera() {
  // Look at the robot from in front of the surface its pads rest on, a little from the side.
  const v = views[0];
  applyView(v, 0);
  v.root.updateMatrixWorld(true);
  const target = new THREE.Vector3();
  v.bodies[0].getWorldPosition(target);
  const n = new THREE.Vector3();
  for (const p of v.pads) n.add(p.group.getWorldDirection(new THREE.Vector3()));
  if (n.lengthSq() < 1e-9) n.set(0, 0, 1);
  n.normalize();
  let side = new THREE.Vector3(0, 0, 1).cross(n);
  if (side.lengthSq() < 1e-6) side = new THREE.Vector3(0, 1, 0);
  side.normalize();
  const dir = n.clone().multiplyScalar(0.6).add(side.multiplyScalar(-0.75)).add(new THREE.Vector3(0, 0, 0.3)).normalize();
  camera.position.copy(target).add(dir.multiplyScalar(1.45));
  controls.target.copy(target);
  controls.update();
}

function cells() {
  const w = canvas.clientWidth;
  const h = canvas.clientHeight;
  if (ui.layout === 'single' || views.length === 1) return [{ view: ui.selected, x: 0, y: 0, w, h }];
  const cols = 2;
  const rows = Math.ceil(views.length / cols);
  const cw = w / cols;
  const ch = h / rows;
  return views.map((_, k) => ({ view: k, x: (k % cols) * cw, y: Math.floor(k / cols) * ch, w: cw, h: ch }));
}

function render() {
  const w = canvas.clientWidth;
  const h = canvas.clientHeight;
  if (canvas.width !== Math.round(w * renderer.getPixelRatio()) || canvas.height !== Math.round(h * renderer.getPixelRatio())) {
    renderer.setSize(w, h, false);
  }
  const labels = $('labels');
  labels.textContent = '';
  for (const c of cells()) {
    const y = h - c.y - c.h; // WebGL's origin is bottom-left
    renderer.setViewport(c.x, y, c.w, c.h);
    renderer.setScissor(c.x, y, c.w, c.h);
    camera.aspect = c.w / Math.max(c.h, 1);
    camera.updateProjectionMatrix();
    renderer.render(views[c.view].scene, camera);
    const label = document.createElement('div');
    label.textContent = runs[c.view].controller;
    label.style.left = `${c.x + 8}px`;
    label.style.top = `${c.y + 8}px`;
    labels.append(label);
  }
}

// ---------------------------------------------------------------------------------------------
// Side panel, timeline and slip plot.
$('title').textContent = DATA.title;
$('scenario').textContent = `${DATA.scenario} · ${robot.name} · scene ${DATA.scene.name} · ${DATA.fps} fps display`;
document.title = `replay: ${DATA.title}`;
const runButtons = runs.map((r, k) => {
  const b = document.createElement('button');
  b.type = 'button';
  b.textContent = r.controller;
  b.addEventListener('click', () => select(k));
  $('controllers').append(b);
  return b;
});
const feetRows = {};
for (const name of feetNames) {
  const tr = document.createElement('tr');
  tr.innerHTML = '<td></td><td></td><td></td><td></td><td></td><td></td>';
  tr.children[0].textContent = name;
  if (name === poor) {
    tr.children[0].style.fontWeight = '700';
    tr.children[0].title = 'the poor foot (smallest true mu)';
  }
  $('feet-body').append(tr);
  feetRows[name] = tr;
}
$('plot-title').textContent = `slip speed of ${poor} (m/s), threshold ${DATA.slip_threshold} m/s`;
$('legend').innerHTML = [
  ...['stance', 'swing', 'slipping', 'lost'].map((s) => `<div><span class="swatch" style="background:${COLORS[s]}"></span>pad ${s}</div>`),
  `<div><span class="swatch" style="background:${COLORS.force}"></span>surface reaction f + f<sub>m,true</sub> z<sub>C</sub>, ${FORCE_SCALE * 1000} mm/N</div>`,
  `<div><span class="swatch" style="background:${COLORS.coneTrue}"></span>true friction cone |f<sub>t</sub>| &le; &mu; (f<sub>z</sub> + f<sub>m</sub>); <span class="swatch" style="background:${COLORS.coneBelieved}"></span>believed (same force space, up to ${CONE_TOP} N)</div>`,
  `<div><span class="swatch" style="background:${COLORS.comPlanned}"></span>CoM planned <span class="swatch" style="background:${COLORS.comAchieved}"></span>CoM achieved</div>`,
  `<div>timeline: ${Object.entries(PHASE_COLORS).map(([k, c]) => `<span class="swatch" style="background:${c}"></span>${k}`).join(' ')}</div>`,
].join('');

const fmt = (x, d) => (x === null || x === undefined || Number.isNaN(x) ? '–' : x.toFixed(d));

function sizeCanvas(c) {
  const r = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(c.clientWidth * r));
  const h = Math.max(1, Math.round(c.clientHeight * r));
  if (c.width !== w || c.height !== h) {
    c.width = w;
    c.height = h;
  }
  const ctx = c.getContext('2d');
  ctx.setTransform(r, 0, 0, r, 0, 0);
  return { ctx, w: c.clientWidth, h: c.clientHeight };
}

function drawPhases() {
  const { ctx, w, h } = sizeCanvas($('phases'));
  ctx.clearRect(0, 0, w, h);
  const run = runs[ui.selected];
  const x = (t) => (duration > 0 ? (t / duration) * w : 0);
  for (const p of run.phases) {
    ctx.fillStyle = PHASE_COLORS[p.phase] ?? '#dddddd';
    ctx.fillRect(x(p.t0), 0, Math.max(1, x(p.t1) - x(p.t0)), h);
    if (p.phase === 'swing' && x(p.t1) - x(p.t0) > 16) {
      ctx.fillStyle = '#3b2a1a';
      ctx.font = '10px system-ui, sans-serif';
      ctx.fillText(p.foot, x(p.t0) + 2, h - 6);
    }
  }
  for (const e of run.events) {
    ctx.fillStyle = EVENT_COLORS[e.event] ?? '#444444';
    ctx.fillRect(x(e.t) - 1, 0, 2, 7);
  }
}

function drawSlipPlot() {
  const { ctx, w, h } = sizeCanvas($('slip-plot'));
  ctx.clearRect(0, 0, w, h);
  const pad = { l: 34, r: 6, t: 6, b: 16 };
  // Scaled to the selected run; the others are clipped at the top.
  let vmax = DATA.slip_threshold * 2;
  const sel = runs[ui.selected].feet.find((g) => g.foot === poor);
  if (sel) for (const v of sel.slip) if (v !== null && v > vmax) vmax = v;
  const x = (t) => pad.l + (duration > 0 ? (t / duration) * (w - pad.l - pad.r) : 0);
  const y = (v) => h - pad.b - (v / vmax) * (h - pad.t - pad.b);
  ctx.strokeStyle = '#c8ced4';
  ctx.strokeRect(pad.l, pad.t, w - pad.l - pad.r, h - pad.t - pad.b);
  ctx.fillStyle = '#66707a';
  ctx.font = '10px system-ui, sans-serif';
  ctx.fillText(vmax.toPrecision(2), 2, pad.t + 8);
  ctx.fillText('0', 2, h - pad.b);
  ctx.fillText(`${duration.toFixed(2)} s`, w - 44, h - 3);
  ctx.setLineDash([3, 3]);
  ctx.strokeStyle = '#999999';
  ctx.beginPath();
  ctx.moveTo(pad.l, y(DATA.slip_threshold));
  ctx.lineTo(w - pad.r, y(DATA.slip_threshold));
  ctx.stroke();
  ctx.setLineDash([]);
  ctx.save();
  ctx.beginPath();
  ctx.rect(pad.l, pad.t, w - pad.l - pad.r, h - pad.t - pad.b);
  ctx.clip();
  const order = runs.map((_, k) => k).filter((k) => k !== ui.selected).concat([ui.selected]);
  for (const k of order) {
    const r = runs[k];
    const f = r.feet.find((g) => g.foot === poor);
    if (!f) continue;
    ctx.strokeStyle = k === ui.selected ? COLORS.slipping : '#b3bac2';
    ctx.lineWidth = k === ui.selected ? 1.6 : 1;
    ctx.beginPath();
    let pen = false;
    f.slip.forEach((v, i) => {
      if (v === null) { pen = false; return; }
      if (pen) ctx.lineTo(x(r.t[i]), y(v));
      else ctx.moveTo(x(r.t[i]), y(v));
      pen = true;
    });
    ctx.stroke();
  }
  ctx.restore();
  ctx.lineWidth = 1;
  ctx.strokeStyle = '#1d232b';
  ctx.beginPath();
  ctx.moveTo(x(ui.t), pad.t);
  ctx.lineTo(x(ui.t), h - pad.b);
  ctx.stroke();
}

function updatePanel(st) {
  $('clock').textContent = `${ui.t.toFixed(3)} s`;
  $('scrub').value = String(ui.t);
  $('s-time').textContent = `${ui.t.toFixed(3)} s of ${duration.toFixed(3)} s`;
  $('s-phase').textContent = st.moving ? `${st.phase} (${st.moving} moves)` : st.phase;
  const s = runs[ui.selected].summary ?? {};
  $('s-steps').textContent = `${st.steps}${s.steps_planned !== undefined ? ` of ${s.steps_planned}` : ''}`;
  const loss = (s.contact_loss ?? []).map((c) => `${c.foot} at ${fmt(c.time_s, 3)} s`).join(', ');
  $('s-run').textContent = `${runs[ui.selected].controller}: ${s.steps_completed ?? '?'} steps, contact loss ${loss || 'none'}, fell ${s.fell ?? '?'}`;
  for (const name of feetNames) {
    const f = st.feet[name];
    const c = feetRows[name].children;
    if (!f) continue;
    c[1].innerHTML = `<span class="swatch" style="background:${COLORS[f.state] ?? COLORS.lost}"></span>${f.state}`;
    c[2].textContent = fmt(f.slip === null ? null : f.slip * 1000, 1);
    c[3].textContent = `${fmt(f.mu_believed, 3)} / ${fmt(f.mu_true, 2)}`;
    c[4].textContent = `${fmt(f.f_m_believed, 1)} / ${fmt(f.f_m_true, 0)}`;
    const [fx, fy, fz] = f.force;
    c[5].textContent = fx === null ? '–' : fmt(Math.hypot(fx, fy, fz), 1);
  }
  runButtons.forEach((b, k) => b.classList.toggle('on', k === ui.selected));
  $('layout').classList.toggle('on', ui.layout === 'grid');
  $('play').innerHTML = ui.playing ? '&#10074;&#10074;' : '&#9654;';
  drawSlipPlot();
}

function update() {
  let st = null;
  views.forEach((v, k) => {
    const s = applyView(v, ui.t);
    if (k === ui.selected) st = s;
  });
  updatePanel(st);
  render();
  return st;
}

function select(k) {
  const idx = typeof k === 'string' ? runs.findIndex((r) => r.controller === k) : k;
  if (!(idx >= 0 && idx < runs.length)) throw new Error(`replay: no run ${k}`);
  ui.selected = idx;
  drawPhases();
  return update();
}

function seek(t) {
  ui.t = Math.min(Math.max(Number(t) || 0, 0), duration);
  return update();
}

function setPlaying(on) {
  ui.playing = on && duration > 0;
  if (ui.playing && ui.t >= duration) ui.t = 0;
  last = null;
  updatePanel(stateOf(runs[ui.selected], ui.t));
}

let last = null;
function loop(now) {
  if (ui.playing) {
    if (last !== null) {
      ui.t += ((now - last) / 1000) * ui.speed;
      if (ui.t >= duration) {
        ui.t = duration;
        ui.playing = false;
      }
      update();
    }
    last = now;
  } else last = null;
  requestAnimationFrame(loop);
}

$('play').addEventListener('click', () => setPlaying(!ui.playing));
$('speed').addEventListener('change', (e) => { ui.speed = Number(e.target.value); });
$('scrub').max = String(duration);
$('scrub').addEventListener('input', (e) => seek(Number(e.target.value)));
$('layout').addEventListener('click', () => { ui.layout = ui.layout === 'single' ? 'grid' : 'single'; update(); });
for (const key of ['cones', 'forces', 'com']) {
  $(`show-${key}`).addEventListener('change', (e) => { show[key] = e.target.checked; update(); });
}
addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLSelectElement || e.target instanceof HTMLInputElement && e.target.type !== 'range') return;
  if (e.code === 'Space') { e.preventDefault(); setPlaying(!ui.playing); }
  if (e.code === 'ArrowRight') seek(ui.t + 1 / DATA.fps);
  if (e.code === 'ArrowLeft') seek(ui.t - 1 / DATA.fps);
});
controls.addEventListener('change', render);
new ResizeObserver(() => { drawPhases(); update(); }).observe($('view'));

/** Screen position of a pad (CSS px, page coordinates): its centre, smallest projected radius
 * and its rim (the projected disk's outline, 32 points). */
function padScreen(foot, viewIndex = ui.selected) {
  const c = cells().find((x) => x.view === viewIndex);
  const v = views[viewIndex];
  const p = v?.pads.find((x) => x.pad.foot === foot);
  if (!c || !p) return null;
  camera.aspect = c.w / Math.max(c.h, 1);
  camera.updateProjectionMatrix();
  v.root.updateMatrixWorld(true);
  const rect = canvas.getBoundingClientRect();
  const toScreen = (local) => {
    const w = p.disk.localToWorld(local.clone()).project(camera);
    return { x: rect.left + c.x + ((w.x + 1) / 2) * c.w, y: rect.top + c.y + ((1 - w.y) / 2) * c.h, z: w.z };
  };
  const center = toScreen(new THREE.Vector3(0, 0, 0));
  let r = Infinity;
  const rim = [];
  for (let k = 0; k < 32; k++) {
    const a = (k / 32) * 2 * Math.PI;
    const e = toScreen(new THREE.Vector3(p.pad.radius * Math.cos(a), p.pad.radius * Math.sin(a), 0));
    r = Math.min(r, Math.hypot(e.x - center.x, e.y - center.y));
    rim.push([e.x, e.y]);
  }
  return { x: center.x, y: center.y, r, rim, depth: center.z };
}

function countsOf(k = ui.selected) {
  const counts = { panels: 0, links: 0, pads: 0, bodies: 0, runs: runs.length };
  views[k].scene.traverse((o) => {
    const kind = o.userData.kind;
    if (kind === 'panel') counts.panels += 1;
    else if (kind === 'link') counts.links += 1;
    else if (kind === 'pad') counts.pads += 1;
    if (kind === 'base' || kind === 'link' || kind === 'carrier') counts.bodies += 1;
  });
  return counts;
}

frameCamera();
const hash = new URLSearchParams(location.hash.slice(1));
if (hash.has('run')) ui.selected = Math.max(0, runs.findIndex((r) => r.controller === hash.get('run')));
if (hash.get('layout') === 'grid') ui.layout = 'grid';
ui.t = Math.min(Math.max(Number(hash.get('t')) || 0, 0), duration);
drawPhases();
update();
$('message').textContent = '';
requestAnimationFrame(loop);

window.replay = {
  ready: true,
  format: DATA.format,
  threeRevision: THREE.REVISION,
  colors: COLORS,
  feet: feetNames,
  poorFoot: poor,
  controllers: runs.map((r) => r.controller),
  duration,
  get counts() { return countsOf(ui.selected); },
  countsOf,
  seek,
  select,
  setLayout(l) { ui.layout = l === 'grid' ? 'grid' : 'single'; return update(); },
  play() { setPlaying(true); },
  pause() { setPlaying(false); },
  setSpeed(x) { ui.speed = Math.min(4, Math.max(0.1, Number(x))); return ui.speed; },
  state() { return stateOf(runs[ui.selected], ui.t); },
  padScreen,
  errors: window.__replayErrors,
};
