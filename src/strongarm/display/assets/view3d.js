"use strict";
// strongarm's 3-D view (display/view3d.py): the arm along its plan, from poses computed in
// Python. Needs the global THREE (three.bundle.js). Exposes window.strongarmView3d.
(function () {
const el = document.getElementById("sa-view3d-data");
if (!el) return;
const D = JSON.parse(el.textContent);
const $ = (id) => document.getElementById(id);
const canvas = $("v3d-canvas"), msg = $("v3d-msg");
const api = {ready: false, error: null, t: 0, playing: false, frames: 0, marked: false,
             duration: D.duration, seek: () => {}, play: () => {}, pause: () => {}};
window.strongarmView3d = api;
function fail(text) {
  api.error = text; msg.textContent = text; msg.style.display = "block";
}
if (typeof THREE === "undefined") { fail("The 3-D view needs three.js, which did not load."); return; }

function decode(b64, type) {
  const bin = atob(b64), buf = new ArrayBuffer(bin.length), u8 = new Uint8Array(buf);
  for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
  return type ? new type(buf) : buf;
}
const T = D.duration, times = D.t, K = times.length, J = D.joints;
const poses = decode(D.poses, Float32Array), tip = decode(D.tip, Float32Array);
const up = new THREE.Vector3().fromArray(D.up);

let renderer;
try {
  renderer = new THREE.WebGLRenderer({canvas, antialias: true, preserveDrawingBuffer: true});
} catch (e) {
  fail("WebGL is not available in this browser, so the 3-D view cannot be drawn.");
  return;
}
renderer.setPixelRatio(window.devicePixelRatio || 1);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf7f8fa);
const camera = new THREE.PerspectiveCamera(40, 16 / 9, 0.01, 100);
camera.up.copy(up);
const C = D.camera, R = C.radius;
camera.near = R / 100; camera.far = R * 60;
const controls = new THREE.OrbitControls(camera, canvas);
function resetView() {
  camera.position.fromArray(C.eye); controls.target.fromArray(C.target);
  camera.updateProjectionMatrix(); controls.update();
}
resetView();
controls.addEventListener("change", () => render());

scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a8a, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.copy(new THREE.Vector3().fromArray(C.eye).add(up.clone().multiplyScalar(3 * R)));
scene.add(sun);

// floor (or a faint reference grid at the lowest point), perpendicular to "up"
const target = new THREE.Vector3().fromArray(C.target);
const toUp = (from) => new THREE.Quaternion().setFromUnitVectors(from, up);
{
  const level = D.floor !== null ? D.floor : target.dot(up) - R;
  const centre = target.clone().sub(up.clone().multiplyScalar(target.dot(up) - level));
  const size = Math.max(1, Math.ceil(R * 4 * 2) / 2);
  const grid = new THREE.GridHelper(size, Math.round(size * 10), 0x9aa0a8, 0xc4c8ce);
  grid.quaternion.copy(toUp(new THREE.Vector3(0, 1, 0)));
  grid.position.copy(centre);
  scene.add(grid);
  if (D.floor !== null) {
    const plane = new THREE.Mesh(new THREE.PlaneGeometry(size, size),
      new THREE.MeshStandardMaterial({color: 0xe9e6df, roughness: 1, transparent: true,
                                       opacity: 0.8, side: THREE.DoubleSide}));
    plane.quaternion.copy(toUp(new THREE.Vector3(0, 0, 1)));
    plane.position.copy(centre.clone().sub(up.clone().multiplyScalar(1e-4 * R)));
    scene.add(plane);
  }
}

// the tip's path
{
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.BufferAttribute(tip, 3));
  scene.add(new THREE.Line(g, new THREE.LineBasicMaterial({color: 0xff7f0e})));
}

// one group per moving joint; parts keep their placement in it
const groups = [scene];
for (let j = 1; j <= J; j++) { const g = new THREE.Group(); scene.add(g); groups.push(g); }
const byName = {};
const highlight = new THREE.Color(0x8c1010);  // emissive: tints a body red

// the closest pair of the certificate: a red segment between the nearest points
const CL = D.closest;
let mark = null;
if (CL && CL.points) {
  mark = new THREE.Group();
  const [a, b] = CL.points.map((p) => new THREE.Vector3().fromArray(p));
  const g = new THREE.BufferGeometry().setFromPoints([a, b]);
  const line = new THREE.Line(g, new THREE.LineBasicMaterial({color: 0xd62728,
                                                              depthTest: false}));
  mark.add(line);
  const s = new THREE.SphereGeometry(Math.max(0.004, R / 90), 12, 8);
  const m = new THREE.MeshBasicMaterial({color: 0xd62728, depthTest: false});
  for (const p of [a, b]) { const o = new THREE.Mesh(s, m); o.position.copy(p); mark.add(o); }
  mark.traverse((o) => { o.renderOrder = 10; });  // drawn over the bodies around it
  mark.visible = false;
  scene.add(mark);
}

// ------------------------------------------------------------ time
const pA = new THREE.Vector3(), pB = new THREE.Vector3();
const qA = new THREE.Quaternion(), qB = new THREE.Quaternion();
function bracket(t) {
  if (t <= 0) return [0, 0];
  if (t >= times[K - 1]) return [K - 2, 1];
  let lo = 0, hi = K - 1;
  while (hi - lo > 1) { const m = (lo + hi) >> 1; if (times[m] <= t) lo = m; else hi = m; }
  return [lo, (t - times[lo]) / (times[lo + 1] - times[lo])];
}
function pose(t) {
  const [i, w] = bracket(t);
  for (let j = 0; j < J; j++) {
    const a = (i * J + j) * 7, b = ((i + 1) * J + j) * 7, g = groups[j + 1];
    pA.set(poses[a], poses[a + 1], poses[a + 2]); pB.set(poses[b], poses[b + 1], poses[b + 2]);
    qA.set(poses[a + 3], poses[a + 4], poses[a + 5], poses[a + 6]);
    qB.set(poses[b + 3], poses[b + 4], poses[b + 5], poses[b + 6]);
    g.position.copy(pA.lerp(pB, w)); g.quaternion.copy(qA.slerp(qB, w));
  }
  // the closest pair shows at its time (within a pose interval)
  const near = CL && Math.abs(t - CL.time_s) <= Math.max(T / (K - 1), 0.01 * T);
  if (mark) mark.visible = !!near;
  api.marked = !!near;
  for (const name of CL ? CL.pair : []) {
    for (const m of byName[name] || []) m.material.emissive.copy(near ? highlight : BLACK);
  }
}
const BLACK = new THREE.Color(0x000000);

function size() {
  const w = Math.max(200, canvas.clientWidth), h = Math.max(150, canvas.clientHeight);
  if (canvas.width !== Math.round(w * renderer.getPixelRatio()) ||
      canvas.height !== Math.round(h * renderer.getPixelRatio())) {
    renderer.setSize(w, h, false);
    camera.aspect = w / h; camera.updateProjectionMatrix();
  }
}
function render() {
  size();
  renderer.render(scene, camera);
  api.frames += 1;
  canvas.dataset.frame = String(api.frames);
}

// ------------------------------------------------------------ controls
const btn = $("v3d-play"), sel = $("v3d-speed"), slider = $("v3d-time"), label = $("v3d-label");
const speeds = [0.05, 0.1, 0.25, 0.5, 1, 2];
let speed = 0.05;
for (const s of speeds) if (T / s >= 2) speed = s;  // at least 2 s of playback
for (const s of speeds) {
  const o = document.createElement("option"); o.value = String(s); o.textContent = s + "×";
  if (s === speed) o.selected = true; sel.appendChild(o);
}
sel.addEventListener("change", () => { speed = parseFloat(sel.value); });
function show(t, fromUser) {
  api.t = Math.max(0, Math.min(T, t));
  pose(api.t);
  slider.value = String(Math.round(1000 * api.t / T));
  label.textContent = "t = " + api.t.toFixed(3) + " s of " + T.toFixed(3) + " s";
  plotCursor(api.t);
  render();
  if (fromUser) document.dispatchEvent(new CustomEvent("strongarm:time",
    {detail: {t: api.t, source: "view3d"}}));
}
function setPlaying(on) {
  api.playing = on; btn.textContent = on ? "Pause" : "Play";
  if (on && api.t >= T) api.t = 0;
}
btn.addEventListener("click", () => setPlaying(!api.playing));
slider.addEventListener("input", () => { setPlaying(false); show(T * slider.value / 1000, true); });
if ($("v3d-closest")) $("v3d-closest").addEventListener("click", () => {
  setPlaying(false); show(CL.time_s, true);
});
$("v3d-reset").addEventListener("click", () => { resetView(); render(); });
// the report's plots (report.js) move the view to the time clicked
document.addEventListener("strongarm:seek", (e) => { setPlaying(false); show(e.detail.t); });
api.seek = (t) => { setPlaying(false); show(t); };
api.play = () => setPlaying(true);
api.pause = () => setPlaying(false);
window.addEventListener("resize", () => render());

// ------------------------------------------------------------ clearance plot
const P = D.clearance, pc = $("v3d-plot");
let plotCursor = () => {};
if (P && pc) {
  const ctx = pc.getContext("2d"), readout = $("v3d-readout");
  const base = document.createElement("canvas");
  const mm = P.distance_m.map((v) => 1000 * v);
  const extra = [P.margin_m, P.clearance_m].filter((v) => typeof v === "number")
    .map((v) => 1000 * v);
  let y0 = Math.min(...mm, ...extra), y1 = Math.max(...mm, ...extra);
  if (!(y1 > y0)) { y0 -= 1; y1 += 1; }
  y0 = Math.min(0, y0); y1 += 0.08 * (y1 - y0);
  const m = {l: 52, r: 12, t: 8, b: 24};
  let W = 0, H = 0, dpr = 1;
  const X = (t) => m.l + t / T * (W - m.l - m.r);
  const Y = (v) => H - m.b - (v - y0) / (y1 - y0) * (H - m.t - m.b);
  const tx = (px) => (px - m.l) / (W - m.l - m.r) * T;
  const drawBase = () => {
    dpr = window.devicePixelRatio || 1;
    W = Math.max(200, pc.clientWidth); H = Math.max(100, pc.clientHeight);
    for (const c of [pc, base]) { c.width = Math.round(W * dpr); c.height = Math.round(H * dpr); }
    const c = base.getContext("2d");
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    c.fillStyle = "#fff"; c.fillRect(0, 0, W, H);
    c.strokeStyle = "#888"; c.lineWidth = 1; c.strokeRect(m.l, m.t, W - m.l - m.r, H - m.t - m.b);
    c.font = "11px sans-serif"; c.fillStyle = "#444"; c.textAlign = "right";
    c.textBaseline = "middle";
    for (const v of [y0, (y0 + y1) / 2, y1]) c.fillText(v.toPrecision(3), m.l - 4, Y(v));
    c.textAlign = "center"; c.textBaseline = "top";
    for (const v of [0, T / 2, T]) c.fillText(v.toPrecision(3), X(v), H - m.b + 4);
    const hl = (v, dash, colour) => {
      if (typeof v !== "number") return;
      c.strokeStyle = colour; c.setLineDash(dash); c.beginPath();
      c.moveTo(m.l, Y(1000 * v)); c.lineTo(W - m.r, Y(1000 * v)); c.stroke();
    };
    hl(P.margin_m, [6, 4], "#d62728");
    hl(P.clearance_m, [2, 3], "#2ca02c");
    c.setLineDash([]); c.strokeStyle = "#1f77b4"; c.lineWidth = 1.8; c.beginPath();
    P.t.forEach((t, i) => (i ? c.lineTo(X(t), Y(mm[i])) : c.moveTo(X(t), Y(mm[i]))));
    c.stroke();
    if (CL && typeof CL.distance_m === "number") {
      c.fillStyle = "#d62728"; c.beginPath();
      c.arc(X(CL.time_s), Y(1000 * CL.distance_m), 4, 0, 2 * Math.PI); c.fill();
    }
  };
  plotCursor = (t) => {
    if (!W) drawBase();
    ctx.setTransform(1, 0, 0, 1, 0, 0); ctx.drawImage(base, 0, 0);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.strokeStyle = "#333"; ctx.lineWidth = 1; ctx.beginPath();
    ctx.moveTo(X(t), m.t); ctx.lineTo(X(t), H - m.b); ctx.stroke();
    let i = 0;
    while (i < P.t.length - 1 && P.t[i + 1] <= t) i++;
    if (i < P.t.length - 1 && t - P.t[i] > P.t[i + 1] - t) i++;
    const pair = P.pairs && P.pair ? P.pairs[P.pair[i]].join(" – ") : "";
    readout.textContent = "t = " + P.t[i].toFixed(3) + " s   clearance " + mm[i].toFixed(1) +
      " mm" + (pair ? "   (" + pair + ")" : "");
  };
  pc.addEventListener("click", (e) => {
    const r = pc.getBoundingClientRect();
    setPlaying(false); show(tx(e.clientX - r.left), true);
  });
  window.addEventListener("resize", () => { drawBase(); plotCursor(api.t); });
}

// ------------------------------------------------------------ the meshes, then go
let last = null, hold = 0;
function frame(ts) {
  if (api.playing && last !== null) {
    const dt = Math.min(0.1, (ts - last) / 1000);
    if (api.t >= T) { hold += dt; if (hold > 0.8) { api.t = 0; hold = 0; } }
    else api.t = Math.min(T, api.t + dt * speed);
    show(api.t);
  }
  last = ts;
  requestAnimationFrame(frame);
}
new THREE.GLTFLoader().parse(decode(D.glb), "", (gltf) => {
  for (const p of D.parts) {
    const o = gltf.scene.getObjectByName(p.node);
    if (!o) continue;
    o.traverse((m) => {
      if (!m.isMesh) return;
      if (!m.geometry.getAttribute("normal")) m.geometry.computeVertexNormals();
      m.material = new THREE.MeshStandardMaterial({
        color: new THREE.Color(p.colour), roughness: 0.6, metalness: 0.05, flatShading: true,
        transparent: p.opacity < 1, opacity: p.opacity, side: THREE.DoubleSide});
      (byName[p.name] = byName[p.name] || []).push(m);
    });
    o.removeFromParent();
    groups[p.group].add(o);
  }
  msg.style.display = "none";
  api.ready = true;
  setPlaying(true);
  show(0);
  requestAnimationFrame(frame);
}, (err) => fail("The 3-D view could not read its meshes: " + (err && err.message || err)));
})();
