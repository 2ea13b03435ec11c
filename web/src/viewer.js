// The plan viewer: the robot, scene and objects moved by the embedded poses, with the controls
// and the plots under the 3D view.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { el, f32, u16, u32, rows } from './data.js';
import { chart, palette } from './plots.js';

const linkColors = [0xd9dde2, 0xf0a040, 0xbfc6ce, 0x8a96a3];
const namedColors = { red: 0xd73a3a, blue: 0x2f6fd6, green: 0x2f9e44, yellow: 0xe8c22a, orange: 0xf08c2e };

function objectColor(name, i) {
  for (const [k, v] of Object.entries(namedColors)) if (name.toLowerCase().includes(k)) return v;
  return [0x2ca02c, 0x9467bd, 0x17becf, 0xd62728][i % 4];
}

// Lighting per vertex (two lights fixed to the camera and a sky term): the fragment shader only
// writes the colour, so a software renderer (headless chromium's SwiftShader) redraws quickly.
const vertexShader = `
uniform vec3 color;
varying vec3 vColor;
void main() {
  vec3 n = normalize(normalMatrix * normal);
  float key = max(dot(n, normalize(vec3(0.4, 0.6, 0.7))), 0.0);
  float fill = max(dot(n, normalize(vec3(-0.6, -0.2, 0.5))), 0.0);
  vColor = color * (0.32 + 0.55 * key + 0.25 * fill + 0.12 * n.y);
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`;
const fragmentShader = `
varying vec3 vColor;
void main() { gl_FragColor = vec4(vColor, 1.0); }`;

function shaded(color) {
  return new THREE.ShaderMaterial({
    uniforms: { color: { value: new THREE.Color().setHex(color, THREE.LinearSRGBColorSpace) } }, vertexShader, fragmentShader,
  });
}

function meshGeometry(m) {
  const q = u16(m.position_u16);
  const pos = new Float32Array(q.length);
  for (let i = 0; i < q.length; i += 3)
    for (let a = 0; a < 3; a++) pos[i + a] = m.min[a] + q[i + a] * m.step[a];
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  g.setIndex(new THREE.BufferAttribute(m.index_u32 ? u32(m.index_u32) : u16(m.index_u16), 1));
  g.computeVertexNormals();
  return g;
}

function shapeObject(shape, geometries, material) {
  let g;
  if (shape.box) g = new THREE.BoxGeometry(...shape.box);
  else if (shape.cylinder) {
    g = new THREE.CylinderGeometry(shape.cylinder[0], shape.cylinder[0], shape.cylinder[1], 32);
    g.rotateX(Math.PI / 2);  // three's cylinders run along y; armkit's along z
  } else if (shape.sphere) g = new THREE.SphereGeometry(shape.sphere, 24, 16);
  else g = geometries[shape.mesh];
  const mesh = new THREE.Mesh(g, material);
  const p = shape.pose;
  mesh.position.set(p[0], p[1], p[2]);
  mesh.quaternion.set(p[3], p[4], p[5], p[6]);
  return mesh;
}

function layout(data) {
  const time = el('span', { class: 'status' });
  const stage = el('span', { class: 'stage' });
  const play = el('button', { text: 'Play' });
  const scrub = el('input', { type: 'range', min: 0, max: 1000, step: 1, value: 0 });
  const speed = el('select', {}, ...[0.25, 0.5, 1, 2, 4].map((s) => el('option', { value: s, text: `${s}×` })));
  speed.value = '1';
  const spheres = el('input', { type: 'checkbox' });
  const path = el('input', { type: 'checkbox', checked: '' });
  const joint = el('select', {}, el('option', { value: -1, text: 'all joints' }),
    ...data.joints.map((j, i) => el('option', { value: i, text: j.name })));
  document.body.append(
    el('header', {}, el('h1', { text: data.title }),
      el('span', { class: 'info', text: `${data.robot} · ${data.segments.length} segments · ${data.duration.toFixed(2)} s · ${data.plan_file}` })),
    el('div', { class: 'controls' }, play, scrub, el('label', {}, 'speed ', speed), time, stage,
      el('label', {}, spheres, ' collision spheres'), el('label', {}, path, ' tool path'),
      el('label', {}, 'plots: ', joint)));
  const view = el('div', { id: 'view3d' });
  document.body.append(view);
  return { time, stage, play, scrub, speed, spheres, path, joint, view };
}

function buildScene(data, ui) {
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xeef1f4);
  const up = new THREE.Vector3(...data.up).normalize();
  const geometries = data.meshes.map(meshGeometry);
  const tracks = data.tracks.map((t, i) => {
    const group = new THREE.Group();
    group.matrixAutoUpdate = true;
    const color = t.kind === 'object' ? objectColor(t.name, i)
      : t.kind === 'gripper' ? 0x555d66 : linkColors[i % linkColors.length];
    const material = shaded(color);
    for (const s of t.shapes) group.add(shapeObject(s, geometries, material));
    const sph = new THREE.Group();  // filled when first shown
    sph.visible = false;
    group.add(sph);
    scene.add(group);
    return { group, spheres: sph, sphereData: t.spheres, kind: t.kind };
  });
  const sceneMaterial = shaded(0xa8b0b8);
  for (const s of data.scene) scene.add(shapeObject(s.shape, geometries, sceneMaterial));
  const tool = f32(data.frames.tool_f32);
  const pathGeometry = new THREE.BufferGeometry();
  pathGeometry.setAttribute('position', new THREE.BufferAttribute(tool, 3));
  const fullPath = new THREE.Line(pathGeometry, new THREE.LineBasicMaterial({ color: 0x9aa6b2 }));
  const traced = new THREE.Line(pathGeometry, new THREE.LineBasicMaterial({ color: 0xe5534b }));
  scene.add(fullPath, traced);
  return { scene, tracks, up, tool, fullPath, traced };
}

// Shows or hides the collision spheres, making them on first use.
let sphereParts = null;
function showSpheres(tracks, show) {
  if (show && !sphereParts) {
    sphereParts = {
      material: new THREE.MeshBasicMaterial({ color: 0x1f6feb, wireframe: true, transparent: true, opacity: 0.35 }),
      unit: new THREE.SphereGeometry(1, 12, 8),
    };
    for (const t of tracks)
      for (const [x, y, z, r] of t.sphereData) {
        const m = new THREE.Mesh(sphereParts.unit, sphereParts.material);
        m.position.set(x, y, z);
        m.scale.setScalar(r);
        t.spheres.add(m);
      }
  }
  for (const t of tracks) t.spheres.visible = show;
}

function frameCamera(world, camera, controls) {
  const box = new THREE.Box3();
  // The robot, the objects and the tool path: the scene (a table) may be much larger.
  for (const t of world.tracks) if (t.kind !== 'gripper') box.expandByObject(t.group);
  box.expandByObject(world.fullPath);
  const centre = box.getCenter(new THREE.Vector3());
  const radius = Math.max(box.getSize(new THREE.Vector3()).length() * 0.5, 0.05);
  const side = Math.abs(world.up.z) > 0.9 ? new THREE.Vector3(1.0, -1.3, 0) : new THREE.Vector3(0, 0, 1);
  side.addScaledVector(world.up, -side.dot(world.up)).normalize();
  const dir = side.multiplyScalar(1.0).addScaledVector(world.up, 0.55).normalize();
  camera.up.copy(world.up);
  camera.position.copy(centre).addScaledVector(dir, radius * 2.4);
  camera.near = radius / 100;
  camera.far = radius * 50;
  camera.updateProjectionMatrix();
  controls.target.copy(centre);
  controls.update();
}

export function startViewer(data) {
  const t0 = performance.now();
  const ui = layout(data);
  const world = buildScene(data, ui);
  const frames = data.frames;
  const poses = f32(frames.poses_f32);
  const nt = data.tracks.length;
  const duration = data.duration;
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  ui.view.append(renderer.domElement);
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  const controls = new OrbitControls(camera, renderer.domElement);
  let time = 0;
  let playing = false;
  let robotVisible = true;
  const qa = new THREE.Quaternion();
  const qb = new THREE.Quaternion();

  function resize() {
    const w = ui.view.clientWidth;
    const h = ui.view.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  function frameTime(i) { return Math.min(i / frames.rate, duration); }
  function applyPoses(t) {
    const last = frames.count - 1;
    let i = Math.min(Math.floor(t * frames.rate), last);
    let a = 0;
    if (i < last) {
      const span = frameTime(i + 1) - frameTime(i);
      a = span > 0 ? Math.min(Math.max((t - frameTime(i)) / span, 0), 1) : 0;
    }
    const j = Math.min(i + 1, last);
    for (let k = 0; k < nt; k++) {
      const p = (i * nt + k) * 7;
      const q = (j * nt + k) * 7;
      const g = world.tracks[k].group;
      g.position.set(poses[p] + a * (poses[q] - poses[p]), poses[p + 1] + a * (poses[q + 1] - poses[p + 1]),
        poses[p + 2] + a * (poses[q + 2] - poses[p + 2]));
      qa.set(poses[p + 3], poses[p + 4], poses[p + 5], poses[p + 6]);
      qb.set(poses[q + 3], poses[q + 4], poses[q + 5], poses[q + 6]);
      g.quaternion.slerpQuaternions(qa, qb, a);
    }
    world.traced.geometry.setDrawRange(0, i + 1);
    world.fullPath.geometry.setDrawRange(0, frames.count);
    return frames.segment[i];
  }
  function render() { renderer.render(world.scene, camera); }
  const plots = [];
  function setTime(t, from) {
    time = Math.min(Math.max(t, 0), duration);
    const k = applyPoses(time);
    const seg = data.segments[k];
    ui.time.textContent = `t = ${time.toFixed(2)} / ${duration.toFixed(2)} s · segment ${k + 1}/${data.segments.length}`;
    ui.stage.textContent = seg.kind + (seg.object ? ` · ${seg.object}` : '') + (seg.held.length ? ` · holding ${seg.held.join(', ')}` : '');
    if (from !== 'scrub') ui.scrub.value = String(Math.round((time / duration) * 1000));
    for (const p of plots) p.setCursor(time);
    render();
  }
  resize();
  applyPoses(0);
  frameCamera(world, camera, controls);
  controls.addEventListener('change', render);
  window.addEventListener('resize', () => { resize(); render(); });
  ui.scrub.addEventListener('input', () => { playing = false; ui.play.textContent = 'Play'; setTime((ui.scrub.value / 1000) * duration, 'scrub'); });
  ui.spheres.addEventListener('change', () => { showSpheres(world.tracks, ui.spheres.checked); render(); });
  ui.path.addEventListener('change', () => { world.fullPath.visible = world.traced.visible = ui.path.checked; render(); });
  let last = 0;
  function tick(now) {
    if (!playing) return;
    const dt = Math.min((now - last) / 1000, 0.1);
    last = now;
    const next = time + dt * Number(ui.speed.value);
    setTime(next >= duration ? duration : next);
    if (time >= duration) { playing = false; ui.play.textContent = 'Play'; return; }
    requestAnimationFrame(tick);
  }
  ui.play.addEventListener('click', () => {
    playing = !playing;
    ui.play.textContent = playing ? 'Pause' : 'Play';
    if (playing) {
      if (time >= duration) time = 0;
      last = performance.now();
      requestAnimationFrame(tick);
    }
  });
  setTime(0);
  const firstFrameMs = performance.now();
  plots.push(...makePlots(data, ui, (t) => setTime(t)));
  for (const p of plots) p.setCursor(time);

  const v = new THREE.Vector3();
  window.armkitView = {
    duration,
    firstFrameMs,
    setupMs: firstFrameMs - t0,
    setTime: (t) => setTime(t),
    time: () => time,
    // The screen position (CSS pixels in the page) of a point given in a track's frame.
    project(track, point) {
      v.set(...point).applyMatrix4(world.tracks[track].group.matrixWorld).project(camera);
      const r = renderer.domElement.getBoundingClientRect();
      return { x: r.left + ((v.x + 1) / 2) * r.width, y: r.top + ((1 - v.y) / 2) * r.height, depth: v.z };
    },
    probe() { return data.probe ? this.project(data.probe.track, data.probe.point) : null; },
    setRobotVisible(show) {
      robotVisible = show;
      for (const t of world.tracks) if (t.kind !== 'object') t.group.visible = robotVisible;
      render();
    },
    setSpheres(show) { ui.spheres.checked = show; showSpheres(world.tracks, show); render(); },
    canvas: renderer.domElement,
    plots: plots.length,
    ready: true,
  };
}

function makePlots(data, ui, onPick) {
  const root = el('div', { class: 'plots' });
  document.body.append(root);
  const P = data.plot;
  const t = f32(P.t_f32);
  const deg = data.joints.every((j) => j.type !== 'prismatic');
  const k = deg ? 180 / Math.PI : 1;
  const unit = deg ? ['deg', 'deg/s', 'deg/s²'] : ['rad or m', 'rad/s or m/s', 'rad/s² or m/s²'];
  const scale = (arr) => Array.from(arr, (x) => x * k);
  const kinds = [
    ['position', P.q_f32, (j) => [j.lower, j.upper]],
    ['velocity', P.qd_f32, (j) => [-j.velocity, j.velocity]],
    ['acceleration', P.qdd_f32, (j) => [-j.acceleration, j.acceleration]],
  ];
  const marks = data.segments.filter((s) => s.event).map((s) => ({
    x: s.start + s.duration, label: `${s.event.type} ${s.event.object}`, color: '#888' }));
  const out = [];
  kinds.forEach(([name, packed, limits], n) => {
    const series = rows(f32(packed), P.count).map((r, i) => ({ label: data.joints[i].name, y: scale(r) }));
    const hlines = [];
    data.joints.forEach((j, i) => {
      for (const y of limits(j)) if (y != null && isFinite(y)) hlines.push({ y: y * k, color: palette[i % palette.length], series: i + 1 });
    });
    out.push(chart(root, { title: `Joint ${name} (${unit[n]}), limits dashed`, x: Array.from(t), xLabel: 'plan time (s)',
      yLabel: unit[n], series, hlines, marks, onPick }));
  });
  const ex = data.execution;
  if (ex && ex.log) {
    const L = ex.log;
    const lt = Array.from(f32(L.t_f32));
    const ref = rows(f32(L.ref_f32), L.count);
    const act = rows(f32(L.actual_f32), L.count);
    const err = rows(f32(L.error_f32), L.count);
    const series = [];
    data.joints.forEach((j, i) => {
      series.push({ label: `${j.name} reference`, y: scale(ref[i]), color: palette[i % palette.length], dash: true });
      series.push({ label: `${j.name} measured`, y: scale(act[i]), color: palette[i % palette.length] });
    });
    const placeMarks = ex.places.map((p) => ({ x: p.time_s, label: `${p.object} ${p.error_mm.toFixed(2)} mm`, color: '#d62728' }));
    const refChart = chart(root, { title: 'Execution: reference (dashed) against measured', x: lt, xLabel: 'execution time (s)',
      yLabel: unit[0], series, marks: placeMarks });
    const errSeries = err.map((r, i) => ({ label: data.joints[i].name, y: scale(r) }));
    errSeries.push({ label: 'end effector (mm)', y: Array.from(f32(L.ee_error_mm_f32)), color: '#000', scale: 'y2' });
    const errChart = chart(root, { title: `Tracking error (reference − ${ex.errors_measured_on || 'measured'}), place errors marked`,
      x: lt, xLabel: 'execution time (s)', yLabel: unit[0], y2Label: 'mm', series: errSeries, marks: placeMarks });
    ui.joint.addEventListener('change', () => {
      const sel = Number(ui.joint.value);
      data.joints.forEach((_, i) => {
        refChart.chart.setSeries(2 * i + 1, { show: sel < 0 || sel === i });
        refChart.chart.setSeries(2 * i + 2, { show: sel < 0 || sel === i });
        errChart.chart.setSeries(i + 1, { show: sel < 0 || sel === i });
      });
    });
  } else if (ex) {
    root.append(el('p', { class: 'note', text: 'Execution report given without its log: no reference/measured curves.' }));
  }
  ui.joint.addEventListener('change', () => {
    const sel = Number(ui.joint.value);
    for (const p of out) data.joints.forEach((_, i) => p.chart.setSeries(i + 1, { show: sel < 0 || sel === i }));
  });
  if (ex) {
    const rowsT = ex.places.map((p) => `${p.object}: ${p.error_mm.toFixed(2)} mm at ${p.time_s.toFixed(2)} s`).join(' · ');
    document.body.append(el('p', { class: 'note', text: `Execution ${ex.completed ? 'completed' : 'STOPPED: ' + ex.fault} in ${ex.duration_s.toFixed(2)} s; end effector rms ${ex.ee_rms_mm.toFixed(2)} mm, max ${ex.ee_max_mm.toFixed(2)} mm. Places: ${rowsT || 'none'}` }));
  }
  return out;
}
