// Drawing for the live page: world from above, panorama, outputs (bars, ring, heat map, time
// series) and the network. Plain canvas 2-D, no library.
"use strict";

const LUT = [];                 // colour() of 256 levels, for heat maps and images
function colourLUT(v) {
  if (!LUT.length) for (let i = 0; i < 256; i++) LUT.push(colour(i / 255).map(Math.round));
  return LUT[Math.max(0, Math.min(255, Math.round((isFinite(v) ? v : 0) * 255)))];
}

function colour(v) {            // 0..1 -> a dark-blue to yellow scale (viridis-like)
  const stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  v = Math.max(0, Math.min(1, isFinite(v) ? v : 0)) * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(v)), f = v - i, a = stops[i], b = stops[i + 1];
  return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])];
}

// a world-to-canvas transform (y up), fitted to the arena or, outdoors, to the route
function worldTransform(world, canvas) {
  let x0, y0, x1, y1;
  if (world.size && !world.outdoor) { x0 = 0; y0 = 0; x1 = world.size[0]; y1 = world.size[1]; }
  else {
    const pts = world.route_points || [[0, 0], [1, 1]];
    x0 = Math.min(...pts.map(p => p[0])); x1 = Math.max(...pts.map(p => p[0]));
    y0 = Math.min(...pts.map(p => p[1])); y1 = Math.max(...pts.map(p => p[1]));
    const m = 0.15 * Math.max(x1 - x0, y1 - y0, 1e-9); x0 -= m; x1 += m; y0 -= m; y1 += m;
  }
  const pad = 14, s = Math.min((canvas.width - 2 * pad) / (x1 - x0), (canvas.height - 2 * pad) / (y1 - y0));
  const ox = pad + ((canvas.width - 2 * pad) - s * (x1 - x0)) / 2, oy = pad + ((canvas.height - 2 * pad) - s * (y1 - y0)) / 2;
  return { s, X: x => ox + (x - x0) * s, Y: y => canvas.height - oy - (y - y0) * s };
}

function drawWorld(canvas, world, frame) {
  const g = canvas.getContext("2d"), T = worldTransform(world, canvas);
  g.clearRect(0, 0, canvas.width, canvas.height);
  if (world.size && !world.outdoor) {
    g.strokeStyle = "#888"; g.lineWidth = 1;
    g.strokeRect(T.X(0), T.Y(world.size[1]), world.size[0] * T.s, world.size[1] * T.s);
  }
  for (const o of world.objects || []) {              // PyBullet furniture
    g.fillStyle = "#c9b79c"; g.strokeStyle = "#7a6a50";
    g.save(); g.translate(T.X(o.position[0]), T.Y(o.position[1])); g.rotate(-(o.yaw || 0) * Math.PI / 180);
    if (o.shape === "cylinder") { g.beginPath(); g.arc(0, 0, o.size[0] * T.s, 0, 2 * Math.PI); g.fill(); g.stroke(); }
    else { const w = o.size[0] * T.s, h = o.size[1] * T.s; g.fillRect(-w / 2, -h / 2, w, h); g.strokeRect(-w / 2, -h / 2, w, h); }
    g.restore();
  }
  g.fillStyle = "#111";
  for (const [x, y] of world.landmarks || []) {        // 2-D landmarks
    g.beginPath(); g.moveTo(T.X(x), T.Y(y) - 6); g.lineTo(T.X(x) - 5, T.Y(y) + 4); g.lineTo(T.X(x) + 5, T.Y(y) + 4); g.fill();
  }
  const route = world.route_points || [];
  if (route.length) {
    g.strokeStyle = "rgba(42,157,52,0.4)"; g.lineWidth = 7; g.lineJoin = "round"; g.beginPath();
    route.forEach(([x, y], i) => i ? g.lineTo(T.X(x), T.Y(y)) : g.moveTo(T.X(x), T.Y(y)));
    if (world.closed) g.closePath();
    g.stroke();
  }
  if (!frame) return;
  const tr = frame.trajectory;
  if (tr && tr.shape[0] > 1) {
    g.strokeStyle = "#1f5fbf"; g.lineWidth = 1; g.beginPath();
    for (let i = 0; i < tr.shape[0]; i++) { const x = T.X(tr.data[2 * i]), y = T.Y(tr.data[2 * i + 1]); i ? g.lineTo(x, y) : g.moveTo(x, y); }
    g.stroke();
  }
  const c = frame.centres;
  if (c) {
    g.fillStyle = "#ffd000"; g.strokeStyle = "#000"; g.lineWidth = 0.6;
    for (let i = 0; i < c.shape[0]; i++) { g.beginPath(); g.arc(T.X(c.data[2 * i]), T.Y(c.data[2 * i + 1]), 3.2, 0, 2 * Math.PI); g.fill(); g.stroke(); }
  }
  const p = frame.pose;
  if (p) for (let b = 0; b < p.shape[0]; b++) {
    const x = T.X(p.data[3 * b]), y = T.Y(p.data[3 * b + 1]), h = p.data[3 * b + 2] * Math.PI / 180, r = 13;
    g.fillStyle = b ? "#888" : (frame.driving ? "#d1401f" : "#2b4c7e");
    g.beginPath();
    g.moveTo(x + r * Math.cos(h), y - r * Math.sin(h));
    g.lineTo(x + r * 0.6 * Math.cos(h + 2.4), y - r * 0.6 * Math.sin(h + 2.4));
    g.lineTo(x + r * 0.6 * Math.cos(h - 2.4), y - r * 0.6 * Math.sin(h - 2.4));
    g.closePath(); g.fill(); g.strokeStyle = "#fff"; g.lineWidth = 1.5; g.stroke();
  }
}

function drawPanorama(canvas, frame) {
  const img = frame.image; if (!img) return;
  const [h, w] = img.shape;
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const g = canvas.getContext("2d"), id = g.createImageData(w, h);
  for (let i = 0; i < w * h; i++) { const v = img.data[i]; id.data[4 * i] = id.data[4 * i + 1] = id.data[4 * i + 2] = v; id.data[4 * i + 3] = 255; }
  g.putImageData(id, 0, 0);
  const p = frame.points;
  if (p) {
    g.strokeStyle = "#ff3020"; g.lineWidth = 1.2;
    for (let i = 0; i < p.shape[0]; i++) { g.beginPath(); g.arc(p.data[2 * i + 1], p.data[2 * i], 4, 0, 2 * Math.PI); g.stroke(); }
  }
}

function drawBars(g, W, H, v) {
  let lo = Math.min(0, ...v), hi = Math.max(1e-9, ...v);
  const bw = W / v.length, y0 = H - 14 - (0 - lo) / (hi - lo) * (H - 20);
  g.fillStyle = "#2b4c7e";
  v.forEach((x, i) => { const y = H - 14 - (x - lo) / (hi - lo) * (H - 20); g.fillRect(i * bw, Math.min(y, y0), Math.max(1, bw - 1), Math.abs(y0 - y)); });
  g.fillStyle = "#556"; g.fillText(`max ${hi.toPrecision(3)}  (${v.length} neurons)`, 4, H - 3);
}

function drawRing(g, W, H, v) {
  const cx = W / 2, cy = H / 2, r0 = Math.min(W, H) * 0.18, r1 = Math.min(W, H) * 0.46, hi = Math.max(1e-9, ...v.map(Math.abs));
  g.strokeStyle = "#ccd"; g.beginPath(); g.arc(cx, cy, r0, 0, 2 * Math.PI); g.stroke();
  g.strokeStyle = "#2b4c7e"; g.lineWidth = 3;
  v.forEach((x, i) => {
    const a = i * 2 * Math.PI / v.length, r = r0 + (r1 - r0) * Math.abs(x) / hi;
    g.beginPath(); g.moveTo(cx + r0 * Math.cos(a), cy - r0 * Math.sin(a)); g.lineTo(cx + r * Math.cos(a), cy - r * Math.sin(a)); g.stroke();
  });
  g.lineWidth = 1; g.fillStyle = "#556"; g.fillText(`0° right, counter-clockwise; max ${hi.toPrecision(3)}`, 4, H - 3);
}

const heatCanvas = document.createElement("canvas");
function drawHeat(g, W, H, data, rows, cols) {       // one pixel per value, scaled up without smoothing
  let lo = Infinity, hi = -Infinity;
  for (const x of data) { if (x < lo) lo = x; if (x > hi) hi = x; }
  const span = hi > lo ? hi - lo : 1;
  heatCanvas.width = cols; heatCanvas.height = rows;
  const h = heatCanvas.getContext("2d"), id = h.createImageData(cols, rows);
  for (let i = 0; i < rows * cols; i++) {
    const [R, G, B] = colourLUT((data[i] - lo) / span);
    id.data[4 * i] = R; id.data[4 * i + 1] = G; id.data[4 * i + 2] = B; id.data[4 * i + 3] = 255;
  }
  h.putImageData(id, 0, 0);
  g.imageSmoothingEnabled = false;
  g.drawImage(heatCanvas, 0, 0, W, H - 14);
  g.fillStyle = "#556"; g.fillText(`${rows} × ${cols}, ${lo.toPrecision(3)} .. ${hi.toPrecision(3)}`, 4, H - 3);
}

function drawSeries(g, W, H, hist) {
  if (!hist.length) return;
  let lo = Math.min(...hist.map(h => h[1])), hi = Math.max(...hist.map(h => h[1]));
  if (hi - lo < 1e-9) { hi += 0.5; lo -= 0.5; }
  const t0 = hist[0][0], t1 = Math.max(hist[hist.length - 1][0], t0 + 1);
  g.strokeStyle = "#1f5fbf"; g.beginPath();
  hist.forEach(([t, v], i) => { const x = (t - t0) / (t1 - t0) * (W - 4) + 2, y = H - 16 - (v - lo) / (hi - lo) * (H - 24); i ? g.lineTo(x, y) : g.moveTo(x, y); });
  g.stroke();
  g.fillStyle = "#556";
  g.fillText(`${hist[hist.length - 1][1].toPrecision(4)}   [${lo.toPrecision(3)}, ${hi.toPrecision(3)}]  ticks ${t0}–${t1}`, 4, H - 3);
}

const ROLE_EDGE = { sensor: "#2a9d34", actuator: "#d98a1f", group: "#2b4c7e" };

// the drawing of `neurosim graph` (neurosim/graph.py: execution layers, link paths), filled by activity
function drawGraph(canvas, info, activity, selected) {
  const G = info.graph, names = info.groups.map(x => x.name), bw = G.box_w;
  const xs = [], ys = [];
  for (const n of names) { const b = G.boxes[n]; xs.push(b.x - bw / 2, b.x + bw / 2); ys.push(b.y - b.h / 2, b.y + b.h / 2); }
  for (const e of G.edges) for (const [x, y] of e.points) { xs.push(x); ys.push(y); }
  const x0 = Math.min(...xs) - 0.2, x1 = Math.max(...xs) + 0.2, y0 = Math.min(...ys) - 0.2, y1 = Math.max(...ys) + 0.2;
  const fit = Math.min(canvas.parentElement.clientWidth - 4, 1500) / (x1 - x0);
  const s = Math.max(fit, 38);                                  // px per inch: room for the names
  const W = Math.ceil((x1 - x0) * s), H = Math.ceil((y1 - y0) * s);
  if (canvas.width !== W || canvas.height !== H) { canvas.width = W; canvas.height = H; }
  const X = x => (x - x0) * s, Y = y => (y1 - y) * s;
  const g = canvas.getContext("2d");
  g.clearRect(0, 0, W, H);
  for (const e of G.edges) {
    g.strokeStyle = g.fillStyle = e.colour; g.lineWidth = e.width; g.setLineDash(e.dashed ? [5, 3] : []);
    g.beginPath(); e.points.forEach(([x, y], i) => i ? g.lineTo(X(x), Y(y)) : g.moveTo(X(x), Y(y))); g.stroke();
    g.setLineDash([]);
    const [ax, ay] = e.points[e.points.length - 2], [bx, by] = e.points[e.points.length - 1];
    const d = Math.hypot(bx - ax, by - ay) || 1, ux = (bx - ax) / d, uy = -(by - ay) / d, hx = X(bx), hy = Y(by);
    g.beginPath(); g.moveTo(hx, hy); g.lineTo(hx - 7 * ux + 3.5 * uy, hy - 7 * uy - 3.5 * ux);
    g.lineTo(hx - 7 * ux - 3.5 * uy, hy - 7 * uy + 3.5 * ux); g.fill();
  }
  const P = {};
  names.forEach((n, i) => {
    const b = G.boxes[n], cx = X(b.x), cy = Y(b.y), w = bw * s, h = b.h * s, a = activity ? activity[i] : 0;
    P[n] = [cx, cy, w, h];
    const [R, Gc, B] = colour(a);
    g.fillStyle = `rgb(${R | 0},${Gc | 0},${B | 0})`;
    g.strokeStyle = n === selected ? "#d1401f" : ROLE_EDGE[b.role]; g.lineWidth = n === selected ? 3 : 2;
    g.fillRect(cx - w / 2, cy - h / 2, w, h); g.strokeRect(cx - w / 2, cy - h / 2, w, h);
    g.fillStyle = a > 0.6 ? "#000" : "#fff"; g.textAlign = "center";
    const f = Math.min(11, w / 6);
    g.font = `bold ${f}px sans-serif`; g.fillText(n, cx, cy - 1);
    g.font = `${f * 0.8}px sans-serif`; g.fillText(info.groups[i].type, cx, cy + f);
  });
  g.textAlign = "start"; g.font = "10px sans-serif";
  return P;
}
