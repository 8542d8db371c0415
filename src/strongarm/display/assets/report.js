"use strict";
(function () {
const D = JSON.parse(document.getElementById("sa-data").textContent);
const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
                "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"];
const col = (j) => COLORS[j % COLORS.length];
const isNum = (v) => typeof v === "number" && isFinite(v);

function fmt(v, p) {
  if (!isNum(v)) return "–";
  p = p || 4;
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(p - 1);
  return String(+v.toPrecision(p));
}
function niceTicks(lo, hi, n) {
  const span = hi - lo;
  if (!(span > 0)) return [lo];
  const raw = span / n, mag = Math.pow(10, Math.floor(Math.log10(raw))), r = raw / mag;
  const step = (r < 1.5 ? 1 : r < 3 ? 2 : r < 7 ? 5 : 10) * mag;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step)
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}
function nearest(xs, x) {
  let lo = 0, hi = xs.length - 1;
  if (x <= xs[0]) return 0;
  if (x >= xs[hi]) return hi;
  while (hi - lo > 1) { const m = (lo + hi) >> 1; if (xs[m] <= x) lo = m; else hi = m; }
  return (x - xs[lo] <= xs[hi] - x) ? lo : hi;
}
function bracket(xs, x) {  // index i and weight w with x = (1-w) xs[i] + w xs[i+1]
  const n = xs.length;
  if (x <= xs[0]) return [0, 0];
  if (x >= xs[n - 1]) return [n - 2 < 0 ? 0 : n - 2, n - 2 < 0 ? 0 : 1];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) { const m = (lo + hi) >> 1; if (xs[m] <= x) lo = m; else hi = m; }
  const d = xs[lo + 1] - xs[lo];
  return [lo, d > 0 ? (x - xs[lo]) / d : 0];
}

// ------------------------------------------------------------ line plots
const GROUPS = {};
class Plot {
  // opt: {series: [{x, y, color, dash, label}], hlines: [{y, color, label}],
  //       vlines: [x], xlabel, unit, group, onclick}
  constructor(el, opt) {
    this.el = el; this.opt = opt;
    this.canvas = el.querySelector("canvas");
    this.readout = el.querySelector(".readout");
    this.base = document.createElement("canvas");
    this.cursor = null;
    (GROUPS[opt.group] = GROUPS[opt.group] || []).push(this);
    this.canvas.addEventListener("mousemove", (e) => {
      const r = this.canvas.getBoundingClientRect();
      const x = this.xinv(e.clientX - r.left);
      for (const p of GROUPS[opt.group]) p.setCursor(x);
    });
    this.canvas.addEventListener("mouseleave", () => {
      for (const p of GROUPS[opt.group]) p.setCursor(null);
    });
    this.canvas.addEventListener("click", (e) => {
      const r = this.canvas.getBoundingClientRect();
      if (opt.onclick) opt.onclick(this.xinv(e.clientX - r.left));
    });
    const leg = el.querySelector(".legend");
    if (leg) {
      leg.innerHTML = "";
      for (const s of opt.series) {
        const sp = document.createElement("span");
        const sw = document.createElement("i");
        sw.style.background = s.color; sw.style.color = s.color;
        if (s.dash) sw.className = "dash";
        sp.appendChild(sw); sp.appendChild(document.createTextNode(s.label));
        leg.appendChild(sp);
      }
      if (opt.hlines.length) {
        const sp = document.createElement("span");
        sp.textContent = "- - limits";
        leg.appendChild(sp);
      }
    }
    this.layout();
  }
  layout() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(200, this.canvas.clientWidth);
    const h = Math.max(120, this.canvas.clientHeight);
    this.w = w; this.h = h; this.dpr = dpr;
    for (const c of [this.canvas, this.base]) {
      c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
    }
    this.m = {l: 62, r: 14, t: 8, b: 30};
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (const s of this.opt.series) {
      for (const v of s.x) { if (v < x0) x0 = v; if (v > x1) x1 = v; }
      for (const v of s.y) { if (isNum(v)) { if (v < y0) y0 = v; if (v > y1) y1 = v; } }
    }
    // show the limits if they are within reach of the data (always for torque)
    const span0 = Math.max(y1 - y0, 1e-9);
    for (const hl of this.opt.hlines) {
      if (this.opt.alwaysLimits || (hl.y > y0 - span0 && hl.y < y1 + span0)) {
        y0 = Math.min(y0, hl.y); y1 = Math.max(y1, hl.y);
      }
    }
    if (!(y1 > y0)) { y0 -= 1; y1 += 1; }
    const pad = 0.06 * (y1 - y0);
    this.x0 = x0; this.x1 = x1 > x0 ? x1 : x0 + 1; this.y0 = y0 - pad; this.y1 = y1 + pad;
    this.drawBase();
    this.drawOverlay();
  }
  xs(v) {
    return this.m.l + (v - this.x0) / (this.x1 - this.x0) * (this.w - this.m.l - this.m.r);
  }
  ys(v) {
    const hh = this.h - this.m.t - this.m.b;
    return this.h - this.m.b - (v - this.y0) / (this.y1 - this.y0) * hh;
  }
  xinv(px) {
    return this.x0 + (px - this.m.l) / (this.w - this.m.l - this.m.r) * (this.x1 - this.x0);
  }
  drawBase() {
    const c = this.base.getContext("2d");
    c.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    c.fillStyle = "#fff"; c.fillRect(0, 0, this.w, this.h);
    const L = this.m.l, R = this.w - this.m.r, T = this.m.t, B = this.h - this.m.b;
    c.font = "11px sans-serif"; c.fillStyle = "#444"; c.strokeStyle = "#e6e6e6"; c.lineWidth = 1;
    c.textAlign = "right"; c.textBaseline = "middle";
    for (const v of niceTicks(this.y0, this.y1, 5)) {
      const y = this.ys(v); c.beginPath(); c.moveTo(L, y); c.lineTo(R, y); c.stroke();
      c.fillText(fmt(v, 3), L - 5, y);
    }
    c.textAlign = "center"; c.textBaseline = "top";
    for (const v of niceTicks(this.x0, this.x1, 8)) {
      const x = this.xs(v); c.beginPath(); c.moveTo(x, T); c.lineTo(x, B); c.stroke();
      c.fillText(fmt(v, 3), x, B + 4);
    }
    c.fillText(this.opt.xlabel, (L + R) / 2, B + 16);
    c.save(); c.translate(12, (T + B) / 2); c.rotate(-Math.PI / 2); c.textBaseline = "middle";
    c.fillText(this.opt.unit, 0, 0); c.restore();
    c.strokeStyle = "#ccc";
    for (const v of this.opt.vlines) {
      const x = this.xs(v); c.beginPath(); c.moveTo(x, T); c.lineTo(x, B); c.stroke();
    }
    c.save(); c.beginPath(); c.rect(L, T, R - L, B - T); c.clip();
    c.lineWidth = 1.2; c.setLineDash([6, 4]);
    for (const hl of this.opt.hlines) {
      c.strokeStyle = hl.color; const y = this.ys(hl.y);
      c.beginPath(); c.moveTo(L, y); c.lineTo(R, y); c.stroke();
    }
    c.lineWidth = 1.8;
    for (const s of this.opt.series) {
      c.strokeStyle = s.color; c.setLineDash(s.dash ? [7, 4] : []);
      c.beginPath();
      let pen = false;
      for (let i = 0; i < s.x.length; i++) {
        if (!isNum(s.y[i])) { pen = false; continue; }
        const x = this.xs(s.x[i]), y = this.ys(s.y[i]);
        if (pen) c.lineTo(x, y); else { c.moveTo(x, y); pen = true; }
      }
      c.stroke();
    }
    c.restore();
    c.setLineDash([]); c.strokeStyle = "#888"; c.lineWidth = 1; c.strokeRect(L, T, R - L, B - T);
  }
  setCursor(x) { this.cursor = x; this.drawOverlay(); }
  drawOverlay() {
    const c = this.canvas.getContext("2d");
    c.setTransform(1, 0, 0, 1, 0, 0);
    c.drawImage(this.base, 0, 0);
    c.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    const x = this.cursor;
    if (x === null || x < this.x0 || x > this.x1) {
      this.readout.textContent = "hover for values";
      return;
    }
    const px = this.xs(x);
    c.strokeStyle = "#333"; c.lineWidth = 1; c.setLineDash([]);
    c.beginPath(); c.moveTo(px, this.m.t); c.lineTo(px, this.h - this.m.b); c.stroke();
    const xu = this.opt.xunit ? " " + this.opt.xunit : "";
    const parts = [this.opt.xname + " = " + fmt(x, 4) + xu];
    for (const s of this.opt.series) {
      const i = nearest(s.x, x), v = s.y[i];
      if (!isNum(v)) continue;
      c.fillStyle = s.color; c.beginPath();
      c.arc(this.xs(s.x[i]), this.ys(v), 3.5, 0, 2 * Math.PI); c.fill();
      parts.push(s.label + " " + fmt(v, 4) + " " + this.opt.unit);
    }
    this.readout.textContent = parts.join("   ");
  }
}

// ------------------------------------------------------------ arm animation
const anim = {frames: 0, t: 0, playing: false};
window.strongarmAnimation = anim;
function setupAnimation() {
  const A = D.anim, canvas = document.getElementById("anim");
  if (!A || !canvas) return null;
  const ctx = canvas.getContext("2d");
  const T = D.t[D.t.length - 1], n = D.names.length;
  const btn = document.getElementById("anim-play"), sel = document.getElementById("anim-speed");
  const scrub = document.getElementById("anim-scrub"), label = document.getElementById("anim-time");
  const speeds = [0.05, 0.1, 0.25, 0.5, 1];
  let speed = 0.05;
  for (const s of speeds) if (T / s >= 2) speed = s;  // at least 2 s of playback
  for (const s of speeds) {
    const o = document.createElement("option"); o.value = String(s); o.textContent = s + "×";
    if (s === speed) o.selected = true; sel.appendChild(o);
  }
  sel.addEventListener("change", () => { speed = parseFloat(sel.value); });
  let hold = 0, last = null;
  const W = canvas.width, H = canvas.height, barW = Math.max(150, 70 * n);
  const [bx0, bx1, by0, by1] = A.bounds;
  const aw = W - barW - 30, ah = H - 64;
  const sc = Math.min(aw / (bx1 - bx0), ah / (by1 - by0));
  const ox = 15 + (aw - sc * (bx1 - bx0)) / 2, oy = 35 + (ah - sc * (by1 - by0)) / 2;
  const X = (p) => ox + (p[0] - bx0) * sc, Y = (p) => oy + (by1 - p[1]) * sc;
  const lerp = (arr, i, w) => {
    const a = arr[i], b = arr[Math.min(i + 1, arr.length - 1)];
    if (typeof a === "number") return a + (b - a) * w;
    return a.map((v, k) => lerp([v, b[k]], 0, w));
  };
  const scale = D.names.map((_, j) => {
    const lo = D.tau_lower[j], hi = D.tau_upper[j];
    let s = Math.max(isNum(lo) ? Math.abs(lo) : 0, isNum(hi) ? Math.abs(hi) : 0);
    if (!(s > 0) && D.tau) for (const r of D.tau) s = Math.max(s, Math.abs(r[j]));
    return s > 0 ? s : 1;
  });
  const closeness = (tau, j) => {
    const lim = tau >= 0 ? D.tau_upper[j] : D.tau_lower[j];
    return isNum(lim) && lim !== 0 ? Math.abs(tau / lim) : 0;
  };
  const barColour = (f) => {
    f = Math.max(0, Math.min(1, f));
    const g = [51, 166, 77], a = [242, 179, 26], r = [217, 26, 26];
    const m = f < 0.7 ? g.map((v, k) => v + (a[k] - v) * f / 0.7)
                      : a.map((v, k) => v + (r[k] - v) * (f - 0.7) / 0.3);
    return "rgb(" + m.map(Math.round).join(",") + ")";
  };
  function stick(pts, colour, width, dash) {
    ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.setLineDash(dash || []);
    ctx.lineCap = "round"; ctx.lineJoin = "round";
    ctx.beginPath(); ctx.moveTo(X(pts[0]), Y(pts[0]));
    for (const p of pts.slice(1)) ctx.lineTo(X(p), Y(p));
    ctx.stroke(); ctx.setLineDash([]);
  }
  function fitText(text, x, y, width, size) {  // shrink, then truncate, to fit width
    let s = size;
    ctx.font = s + "px sans-serif";
    while (s > 8 && ctx.measureText(text).width > width) { s -= 1; ctx.font = s + "px sans-serif"; }
    let t = text;
    while (t.length > 2 && ctx.measureText(t).width > width) t = t.slice(0, -2) + "…";
    ctx.fillText(t, x, y);
  }
  function legend(x, y) {
    const items = [["#c8c8c8", [], "start"], ["#c8c8c8", [6, 5], "end"],
                   ["#ff7f0e", [], "tip path"], ["#1f77b4", [], "arm"]];
    if (A.bb_points) items.push(["rgba(120,120,120,0.7)", [8, 5], "Bang-bang"]);
    ctx.font = "11px sans-serif"; ctx.textBaseline = "middle";
    for (const [c, dash, text] of items) {
      ctx.strokeStyle = c; ctx.lineWidth = 3; ctx.setLineDash(dash);
      ctx.beginPath(); ctx.moveTo(x, y); ctx.lineTo(x + 18, y); ctx.stroke(); ctx.setLineDash([]);
      ctx.fillStyle = "#555"; ctx.fillText(text, x + 22, y); x += 30 + ctx.measureText(text).width;
    }
    ctx.fillStyle = "#d62728"; ctx.beginPath(); ctx.arc(x + 5, y, 4.5, 0, 2 * Math.PI); ctx.fill();
    ctx.fillStyle = "#555"; ctx.fillText("tip", x + 13, y); x += 40;
    if (A.payload) {
      ctx.fillStyle = "#9467bd"; ctx.beginPath(); ctx.arc(x + 6, y, 6, 0, 2 * Math.PI); ctx.fill();
      ctx.fillStyle = "#555"; ctx.fillText("payload", x + 16, y);
    }
    ctx.textBaseline = "alphabetic";
  }
  function draw(t) {
    const [i, w] = bracket(D.t, t);
    const pts = lerp(A.points, i, w);
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
    ctx.font = "15px sans-serif"; ctx.fillStyle = "#222"; ctx.textAlign = "left";
    ctx.textBaseline = "alphabetic";
    ctx.fillText(D.robot + " " + D.task + "   t = " + t.toFixed(3) + " s of " +
                 T.toFixed(3) + " s", 15, 22);
    // grid, start and end poses
    ctx.strokeStyle = "#eee"; ctx.lineWidth = 1;
    ctx.font = "10px sans-serif"; ctx.fillStyle = "#999";
    for (const v of niceTicks(bx0, bx1, 6)) {
      ctx.beginPath(); ctx.moveTo(X([v, 0]), Y([0, by0])); ctx.lineTo(X([v, 0]), Y([0, by1]));
      ctx.stroke();
      ctx.fillText(fmt(v, 2), X([v, 0]) + 2, Y([0, by0]) - 3);
    }
    for (const v of niceTicks(by0, by1, 6)) {
      ctx.beginPath(); ctx.moveTo(X([bx0, 0]), Y([0, v])); ctx.lineTo(X([bx1, 0]), Y([0, v]));
      ctx.stroke();
      ctx.fillText(fmt(v, 2), X([bx0, 0]) + 2, Y([0, v]) - 3);
    }
    ctx.font = "11px sans-serif"; ctx.fillStyle = "#777";
    ctx.fillText(A.axes[0] + " →  " + A.axes[1] + " ↑  (m)", 15, H - 8);
    legend(15 + 90, H - 11);
    stick(A.points[0], "#c8c8c8", 3);
    stick(A.points[A.points.length - 1], "#c8c8c8", 2, [6, 5]);
    // time-optimal ghost
    if (A.bb_points) {
      const [bi, bw] = bracket(A.bb_t, Math.min(t, A.bb_t[A.bb_t.length - 1]));
      stick(lerp(A.bb_points, bi, bw), "rgba(120,120,120,0.7)", 4, [8, 5]);
    }
    // tip path so far
    const tip = pts.length - 1;
    ctx.strokeStyle = "#ff7f0e"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(X(A.points[0][tip]), Y(A.points[0][tip]));
    for (let k = 1; k <= i; k++) ctx.lineTo(X(A.points[k][tip]), Y(A.points[k][tip]));
    ctx.lineTo(X(pts[tip]), Y(pts[tip])); ctx.stroke();
    // the arm
    stick(pts, "#1f77b4", 7);
    ctx.fillStyle = "#222"; ctx.fillRect(X(pts[0]) - 7, Y(pts[0]) - 7, 14, 14);
    for (let k = 1; k < tip; k++) {
      ctx.beginPath(); ctx.arc(X(pts[k]), Y(pts[k]), 5, 0, 2 * Math.PI);
      ctx.fillStyle = "#fff"; ctx.fill();
      ctx.strokeStyle = "#1f77b4"; ctx.lineWidth = 2.5; ctx.stroke();
    }
    ctx.fillStyle = "#d62728"; ctx.beginPath();
    ctx.arc(X(pts[tip]), Y(pts[tip]), 5.5, 0, 2 * Math.PI); ctx.fill();
    if (A.payload) {
      const pp = lerp(A.payload, i, w);
      ctx.strokeStyle = "#9467bd"; ctx.lineWidth = 1.5; ctx.beginPath();
      ctx.moveTo(X(pts[tip]), Y(pts[tip])); ctx.lineTo(X(pp), Y(pp)); ctx.stroke();
      ctx.fillStyle = "#9467bd"; ctx.beginPath();
      ctx.arc(X(pp), Y(pp), 10, 0, 2 * Math.PI); ctx.fill();
      ctx.strokeStyle = "#222"; ctx.lineWidth = 1; ctx.stroke();
    }
    // torque bars, % of limit
    const bl = W - barW, top = 60, bot = H - 40, zero = (top + bot) / 2;
    const hgt = (bot - top) / 2 / 1.25;
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1; ctx.beginPath();
    ctx.moveTo(bl, zero); ctx.lineTo(W - 10, zero); ctx.stroke();
    ctx.font = "11px sans-serif"; ctx.textAlign = "center";
    const cw = (barW - 10) / n;
    for (let j = 0; j < n; j++) {
      const cx = bl + cw * (j + 0.5);
      const tau = D.tau ? lerp(D.tau, i, w)[j] : 0;
      const h = tau / scale[j] * hgt;
      ctx.fillStyle = barColour(closeness(tau, j));
      ctx.fillRect(cx - cw * 0.3, Math.min(zero, zero - h), cw * 0.6, Math.abs(h));
      ctx.strokeStyle = "#222"; ctx.lineWidth = 2.5;
      for (const lim of [D.tau_lower[j], D.tau_upper[j]]) {
        if (!isNum(lim)) continue;
        const y = zero - lim / scale[j] * hgt;
        ctx.beginPath(); ctx.moveTo(cx - cw * 0.4, y); ctx.lineTo(cx + cw * 0.4, y); ctx.stroke();
      }
      ctx.fillStyle = "#222";
      fitText(D.names[j], cx, bot + 16, cw * 0.95, 11);
      fitText(fmt(tau, 3) + " N·m", cx, top - 8, cw * 0.95, 11);
    }
    ctx.textAlign = "left"; ctx.font = "12px sans-serif";
    ctx.fillText("torque (bar) / limits (lines)", bl, 22);
    label.textContent = "t = " + t.toFixed(3) + " s";
    scrub.value = String(Math.round(1000 * t / T));
  }
  function frame(ts) {
    if (anim.playing && last !== null) {
      const dt = Math.min(0.1, (ts - last) / 1000);
      if (anim.t >= T) { hold += dt; if (hold > 0.8) { anim.t = 0; hold = 0; } }
      else anim.t = Math.min(T, anim.t + dt * speed);
    }
    last = ts;
    draw(anim.t);
    anim.frames += 1;
    canvas.dataset.frame = String(anim.frames);
    requestAnimationFrame(frame);
  }
  btn.addEventListener("click", () => {
    anim.playing = !anim.playing; btn.textContent = anim.playing ? "Pause" : "Play";
    if (anim.playing && anim.t >= T) anim.t = 0;
  });
  scrub.addEventListener("input", () => {
    anim.playing = false; btn.textContent = "Play"; anim.t = T * scrub.value / 1000;
  });
  anim.playing = true;
  draw(0);
  requestAnimationFrame(frame);
  return {seek: (t) => {
    anim.t = Math.max(0, Math.min(T, t)); anim.playing = false; btn.textContent = "Play";
  }};
}

// ------------------------------------------------------------ wire everything up
const player = setupAnimation();
const plots = [];
for (const p of D.plots) {
  const el = document.getElementById("plot-" + p.key);
  if (!el) continue;
  const series = p.y.map((y, j) => ({x: D.t, y: y, color: col(j), label: D.names[j]}));
  const hlines = [];
  p.y.forEach((_, j) => {
    for (const v of [p.lower[j], p.upper[j]]) if (isNum(v)) hlines.push({y: v, color: col(j)});
  });
  plots.push(new Plot(el, {series, hlines, vlines: D.knot_times, xlabel: "t (s)", xname: "t",
    xunit: "s", unit: p.unit, group: "time", alwaysLimits: p.key === "tau",
    onclick: (t) => {
      if (player) player.seek(t);
      document.dispatchEvent(new CustomEvent("strongarm:seek", {detail: {t}}));  // 3-D view
    }}));
}
// the 3-D view's time slider (view3d.js) moves the plots' cursor and the animation
document.addEventListener("strongarm:time", (e) => {
  for (const p of GROUPS.time || []) p.setCursor(e.detail.t);
  if (player) player.seek(e.detail.t);
});
if (D.bb) {
  const T = D.t[D.t.length - 1], Tb = D.bb.t[D.bb.t.length - 1];
  const s1 = D.t.map((v) => v / T), s2 = D.bb.t.map((v) => v / Tb);
  const mk = (key, bbkey, unit, id) => {
    const el = document.getElementById(id);
    const src = D.plots.find((p) => p.key === key);
    if (!el || !src) return;
    const series = [];
    src.y.forEach((y, j) => series.push({x: s1, y: y, color: col(j),
      label: D.names[j] + " smooth"}));
    D.bb[bbkey].forEach((y, j) => series.push({x: s2, y: y, color: col(j), dash: true,
      label: D.names[j] + " Bang-bang"}));
    const hlines = [];
    if (key === "tau") src.y.forEach((_, j) => {
      for (const v of [src.lower[j], src.upper[j]]) {
        if (isNum(v)) hlines.push({y: v, color: col(j)});
      }
    });
    plots.push(new Plot(el, {series, hlines, vlines: [], xlabel: "t/T", xname: "t/T",
      xunit: "", unit: unit, group: "cmp", alwaysLimits: true}));
  };
  mk("q", "q", "rad", "cmp-q");
  mk("tau", "tau", "N·m", "cmp-tau");
}
let resizeTimer = null;
window.addEventListener("resize", () => {
  clearTimeout(resizeTimer);
  resizeTimer = setTimeout(() => plots.forEach((p) => p.layout()), 100);
});
window.strongarmReport = {plots: plots.length, animation: !!player};
})();
