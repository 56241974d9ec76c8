// passim view: places the robot's shapes at the poses computed by passim, frame by frame.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { STLLoader } from 'three/addons/loaders/STLLoader.js';
import { ColladaLoader } from 'three/addons/loaders/ColladaLoader.js';
import { OBJLoader } from 'three/addons/loaders/OBJLoader.js';

const D = JSON.parse(document.getElementById('passim-data').textContent);
const $ = (id) => document.getElementById(id);

// Base64 to bytes, and little-endian Float32 arrays.
function bytes(b64) {
  const s = atob(b64);
  const u = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
  return u;
}
const f32 = (b64) => new Float32Array(bytes(b64).buffer);

const times = f32(D.times);
const nFrames = D.frames;
const nBodies = D.bodies.length;
const reference = f32(D.reference);
const runs = D.runs.map((r) => ({ ...r, poses: f32(r.poses), ee: f32(r.ee) }));
// The meshes: STL as a geometry; COLLADA and OBJ as an object, whose materials are replaced
// by the URDF's colour when drawn. Nothing is fetched: a texture a COLLADA file names is
// replaced by an empty image (the URDF colour is drawn anyway).
const BLANK = 'data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAQAAAC1HAwCAAAAC0lEQVR42mNkYAAAAAYAAjCB0C8AAAAASUVORK5CYII=';
const offline = new THREE.LoadingManager();
offline.setURLModifier(() => BLANK);
const stl = new STLLoader();
const text = (b64) => new TextDecoder().decode(bytes(b64));
const meshes = D.meshes.map((m, i) => {
  switch (D.mesh_formats[i]) {
    case 'dae': {
      const scene = new ColladaLoader(offline).parse(text(m), '').scene;
      // The loader turns a Z-up file into three.js's Y-up by a rotation; this scene, like
      // a URDF link frame, is Z-up, so a Z-up file is used as it is and a Y-up one turned up.
      const zUp = Math.abs(scene.rotation.x + Math.PI / 2) < 1e-9;
      scene.rotation.set(zUp ? 0 : Math.PI / 2, 0, 0);
      return { object: scene };
    }
    case 'obj': return { object: new OBJLoader(offline).parse(text(m)) };
    default: return { geometry: stl.parse(bytes(m).buffer) };
  }
});

// The scene, z up.
THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
$('view').appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf4f4f2);
scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(3, -4, 6);
scene.add(sun);

// Where the runs go: the extent of the reference path and of every base path.
const box = new THREE.Box3();
const point = (a, i) => new THREE.Vector3(a[i], a[i + 1], a[i + 2]);
for (let f = 0; f < nFrames; f++) {
  box.expandByPoint(point(reference, f * nBodies * 7));
  for (const r of runs) {
    for (const p of [point(r.poses, f * nBodies * 7), point(r.ee, f * 3)]) {
      if (Number.isFinite(p.x + p.y + p.z)) box.expandByPoint(p);
    }
  }
}
const size = box.getSize(new THREE.Vector3());
const centre = box.getCenter(new THREE.Vector3());
const spacing = size.y + 2;
const reach = Math.max(size.x, size.y, 1) + 1;
const grid = new THREE.GridHelper(2 * Math.ceil(reach), 2 * Math.ceil(reach), 0x999999, 0xcccccc);
grid.rotation.x = Math.PI / 2;
grid.position.set(Math.round(centre.x), Math.round(centre.y), D.ground);
scene.add(grid);
const ground = new THREE.Mesh(
  new THREE.PlaneGeometry(reach * 2, reach * 2),
  new THREE.MeshStandardMaterial({ color: 0xe9e9e4, roughness: 1 }),
);
ground.position.set(grid.position.x, grid.position.y, D.ground - 0.002);
scene.add(ground);

function geometryOf(s) {
  switch (s.type) {
    case 'box': return new THREE.BoxGeometry(...s.size);
    case 'sphere': return new THREE.SphereGeometry(s.radius, 24, 16);
    case 'cylinder': return new THREE.CylinderGeometry(s.radius, s.radius, s.length, 28).rotateX(Math.PI / 2);
    case 'mesh': return meshes[s.mesh].geometry;
    default: return null;
  }
}

// A robot: one group per body, its shapes placed in the body's frame.
function makeRobot(color, ghost) {
  const bodies = D.bodies.map((b) => {
    const g = new THREE.Group();
    for (const s of b.shapes) {
      let obj;
      if (s.type === 'axis') {
        if (ghost) continue;
        const line = new THREE.BufferGeometry().setFromPoints([
          new THREE.Vector3(0, 0, -s.length / 2), new THREE.Vector3(0, 0, s.length / 2)]);
        obj = new THREE.Line(line, new THREE.LineBasicMaterial({ color: 0xd01a1a }));
      } else {
        const c = s.color && !ghost ? new THREE.Color(s.color[0], s.color[1], s.color[2]) : new THREE.Color(color);
        const material = new THREE.MeshStandardMaterial({
          color: c, roughness: 0.6, metalness: 0.05,
          transparent: ghost || (s.color && s.color[3] < 1), opacity: ghost ? 0.22 : (s.color ? s.color[3] : 1),
          depthWrite: !ghost,
        });
        if (s.type === 'mesh' && meshes[s.mesh].object) {
          obj = meshes[s.mesh].object.clone();
          obj.traverse((o) => { if (o.isMesh) o.material = material; });
          const inner = new THREE.Group();
          inner.add(obj);
          obj = inner;
        } else {
          obj = new THREE.Mesh(geometryOf(s), material);
        }
        if (s.type === 'mesh') obj.scale.set(...s.scale);
      }
      obj.position.set(s.pose[0], s.pose[1], s.pose[2]);
      obj.quaternion.set(s.pose[3], s.pose[4], s.pose[5], s.pose[6]);
      g.add(obj);
    }
    return g;
  });
  const root = new THREE.Group();
  bodies.forEach((g) => root.add(g));
  return { root, bodies };
}

function place(robot, poses, f) {
  for (let b = 0; b < nBodies; b++) {
    const i = (f * nBodies + b) * 7;
    const g = robot.bodies[b];
    g.visible = Number.isFinite(poses[i] + poses[i + 1] + poses[i + 2]);
    if (!g.visible) continue;
    g.position.set(poses[i], poses[i + 1], poses[i + 2]);
    g.quaternion.set(poses[i + 3], poses[i + 4], poses[i + 5], poses[i + 6]);
  }
}

function line(points, material) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(points, 3));
  const l = new THREE.Line(geometry, material);
  if (material.isLineDashedMaterial) l.computeLineDistances();
  return l;
}

// The base's path: the root body's position at every frame.
function basePath(poses, z) {
  const p = new Float32Array(nFrames * 3);
  for (let f = 0; f < nFrames; f++) {
    const i = f * nBodies * 7;
    p.set([poses[i], poses[i + 1], z], f * 3);
  }
  return p;
}

const refPath = basePath(reference, D.ground + 0.004);
for (const [k, r] of runs.entries()) {
  r.group = new THREE.Group();
  r.robot = makeRobot(r.color, false);
  r.ghost = makeRobot(0x303030, true);
  r.path = line(basePath(r.poses, D.ground + 0.006), new THREE.LineBasicMaterial({ color: r.color }));
  r.trace = line(r.ee, new THREE.LineBasicMaterial({ color: r.color, transparent: true, opacity: 0.7 }));
  r.refLine = line(refPath, new THREE.LineDashedMaterial({ color: 0x000000, dashSize: 0.08, gapSize: 0.06 }));
  r.group.add(r.robot.root, r.ghost.root, r.path, r.trace, r.refLine);
  // The payloads: small spheres on their bodies, shown from their start.
  r.payloads = r.payload ? D.payloads.map((p) => {
    const m = new THREE.Mesh(new THREE.SphereGeometry(p.radius, 20, 14),
      new THREE.MeshStandardMaterial({ color: 0x222222, metalness: 0.6, roughness: 0.3 }));
    m.position.set(...p.point);
    r.robot.bodies[p.body].add(m);
    return { mesh: m, start: p.start };
  }) : [];
  // Where it diverged: a red ring on the ground at the base's last pose.
  if (r.diverged) {
    const last = Math.max(r.frames - 1, 0) * nBodies * 7;
    r.mark = new THREE.Mesh(new THREE.TorusGeometry(0.25, 0.03, 10, 40), new THREE.MeshBasicMaterial({ color: 0xb41414 }));
    r.mark.position.set(r.poses[last], r.poses[last + 1], D.ground + 0.01);
    r.group.add(r.mark);
  }
  r.group.userData.index = k;
  scene.add(r.group);
  const row = document.createElement('label');
  row.className = 'run';
  row.innerHTML = `<input type="checkbox" checked><span class="swatch" style="background:${r.color}"></span>` +
    `<span>${r.name}</span><span class="status"></span>`;
  r.checkbox = row.querySelector('input');
  r.statusEl = row.querySelector('.status');
  r.checkbox.addEventListener('change', () => { show(); writeHash(); });
  $('runs').appendChild(row);
}
$('title').textContent = D.title;

const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);
camera.position.set(centre.x - 0.2 * reach, centre.y - 1.2 * reach, centre.z + 0.8 * reach);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(centre.x, centre.y, centre.z);
controls.update();

// State: the frame, playing or not, speed, which runs, layout.
const slider = $('slider');
slider.max = nFrames - 1;
let frame = 0;
let playing = true;
let clock = 0;
let last = null;

function frameAt(t) {
  let lo = 0;
  let hi = nFrames - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (times[mid] <= t + 1e-6) lo = mid; else hi = mid - 1;
  }
  return lo;
}

function show() {
  const side = $('layout').value === 'side';
  const visible = runs.filter((r) => r.checkbox.checked);
  for (const r of runs) {
    r.group.visible = r.checkbox.checked;
    const k = visible.indexOf(r);
    r.group.position.set(0, side ? k * spacing : 0, 0);
    // Overlaid, one ghost and one reference path are enough.
    const first = side || k === 0;
    r.ghost.root.visible = $('ghost').checked && first;
    r.refLine.visible = first;
  }
  setFrame(frame);
}

function setFrame(f) {
  frame = Math.min(Math.max(f, 0), nFrames - 1);
  const t = times[frame];
  slider.value = frame;
  $('clock').textContent = `t = ${t.toFixed(2)} s`;
  for (const r of runs) {
    const f = Math.min(frame, r.frames - 1);
    place(r.robot, r.poses, f);
    place(r.ghost, reference, frame);
    r.path.geometry.setDrawRange(0, f + 1);
    r.trace.geometry.setDrawRange(0, f + 1);
    let on = false;
    for (const p of r.payloads) { p.mesh.visible = t >= p.start; on = on || p.mesh.visible; }
    const gone = r.diverged && t >= r.diverged.t;
    if (r.mark) r.mark.visible = gone;
    r.statusEl.className = gone ? 'status diverged' : 'status';
    r.statusEl.textContent = gone ? `diverged at t = ${r.diverged.t} s: ${r.diverged.reason}`
      : `${r.controller}, ${r.status}${on ? ', payload on' : ''}`;
  }
}

function writeHash() {
  const names = runs.filter((r) => r.checkbox.checked).map((r) => `&run=${encodeURIComponent(r.name)}`);
  const all = names.length === runs.length ? '' : names.join('');
  const layout = $('layout').value === 'side' ? '&layout=side' : '';
  history.replaceState(null, '', `#t=${times[frame].toFixed(2)}${all}${layout}`);
}

// The URL fragment: #t=SECONDS pauses there; run=NAME (repeatable) shows only those runs;
// layout=side puts them side by side.
function readHash() {
  const params = new URLSearchParams(location.hash.slice(1));
  const wanted = params.getAll('run').flatMap((s) => s.split(','));
  if (wanted.length) for (const r of runs) r.checkbox.checked = wanted.includes(r.name);
  if (params.has('layout')) $('layout').value = params.get('layout') === 'side' ? 'side' : 'overlaid';
  if (params.has('t')) {
    playing = false;
    frame = frameAt(Number(params.get('t')) || 0);
    clock = times[frame];
  }
  $('play').textContent = playing ? 'Pause' : 'Play';
  show();
}

slider.addEventListener('input', () => { playing = false; $('play').textContent = 'Play'; setFrame(Number(slider.value)); clock = times[frame]; writeHash(); });
$('play').addEventListener('click', () => {
  playing = !playing;
  if (playing && frame >= nFrames - 1) { frame = 0; clock = times[0]; }
  $('play').textContent = playing ? 'Pause' : 'Play';
  if (!playing) writeHash();
});
$('layout').addEventListener('change', () => { show(); writeHash(); });
$('ghost').addEventListener('change', show);
window.addEventListener('hashchange', readHash);

function resize() {
  renderer.setSize(window.innerWidth, window.innerHeight);
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();
readHash();

function tick(now) {
  if (playing && last !== null) {
    clock += ((now - last) / 1000) * Number($('speed').value);
    if (clock > times[nFrames - 1]) { clock = times[nFrames - 1]; playing = false; $('play').textContent = 'Play'; }
    setFrame(frameAt(clock));
  }
  last = now;
  controls.update();
  renderer.render(scene, camera);
  requestAnimationFrame(tick);
}
requestAnimationFrame(tick);
// For scripts driving the page (the browser test): the state and a way to set it.
window.passimView = { ready: true, frames: nFrames, frame: () => frame, time: () => times[frame], setFrame };
