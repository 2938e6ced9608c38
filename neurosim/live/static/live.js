// The live page: one websocket to the run; frames in (binary, latest only), commands out.
"use strict";

const $ = id => document.getElementById(id);
const state = { info: null, ws: null, frames: {}, counts: {}, status: null, plots: [], selected: null,
                activity: null, activityMax: null, boxes: {}, lastError: null, lastSet: null, drive: null,
                drawMs: {}, paints: 0 };   // time spent drawing each kind of view (ms), paints so far
window.liveState = state;                         // for the tests and the curious

function unpack(buf) {
  const dv = new DataView(buf), n = dv.getUint32(0, true);
  const head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  let off = 4 + n; const parts = {};
  for (const [name, dtype, shape] of head.parts) {
    const count = shape.reduce((a, b) => a * b, 1), size = count * (dtype === "u8" ? 1 : 4);
    parts[name] = { shape, data: dtype === "u8" ? new Uint8Array(buf, off, count) : new Float32Array(buf, off, count) };
    off += size + ((4 - size % 4) % 4);
  }
  return [head, parts];
}

function send(msg) { if (state.ws && state.ws.readyState === 1) state.ws.send(JSON.stringify(msg)); }

function message(text, err) {
  const p = document.createElement("div"); p.textContent = text; if (err) p.className = "err";
  $("messages").prepend(p);
  while ($("messages").childNodes.length > 20) $("messages").lastChild.remove();
}

function subscribe() {
  const views = ["status", "world", "activity", ...state.plots.map(p => "group:" + p.ref)];
  if (state.info.panorama) views.push("panorama");
  send({ type: "subscribe", views });
}

// -- the output plots ----------------------------------------------------------------------------
function outputShape(ref) {
  const [g, o] = ref.split(".");
  const grp = state.info.groups.find(x => x.name === g);
  return grp && grp.outputs[o || Object.keys(grp.outputs)[0]];
}

function addPlot(ref) {
  if (!ref.includes(".")) { const g = state.info.groups.find(x => x.name === ref); if (g) ref += "." + Object.keys(g.outputs)[0]; }
  if (state.plots.find(p => p.ref === ref)) return;
  const shape = outputShape(ref);
  if (!shape) { message(`no output ${ref}`, true); return; }
  const size = shape.reduce((a, b) => a * b, 1);
  const kind = size === 1 ? "series" : shape.length >= 2 ? "heat" : "bars";
  const div = document.createElement("div"); div.className = "plot";
  div.innerHTML = `<div class="title"><span>${ref} <small>[${shape.join(" × ")}]</small></span><span></span></div>`;
  const canvas = document.createElement("canvas"); canvas.width = 500; canvas.height = kind === "heat" ? 220 : 140;
  canvas.dataset.ref = ref; div.appendChild(canvas);
  const plot = { ref, shape, kind, canvas, hist: [], div, frames: 0 };
  const tools = div.querySelector(".title span:last-child");
  if (kind === "bars") {
    const b = document.createElement("button"); b.textContent = "ring";
    b.onclick = () => { plot.kind = plot.kind === "bars" ? "ring" : "bars"; b.textContent = plot.kind === "bars" ? "ring" : "bars"; };
    tools.appendChild(b);
  }
  const x = document.createElement("button"); x.textContent = "×";
  x.onclick = () => { state.plots = state.plots.filter(p => p !== plot); div.remove(); subscribe(); };
  tools.appendChild(x);
  $("plots").appendChild(div);
  state.plots.push(plot);
  subscribe();
}

function drawPlot(plot, head, value) {
  plot.frames++;
  const g = plot.canvas.getContext("2d"), W = plot.canvas.width, H = plot.canvas.height;
  g.clearRect(0, 0, W, H); g.font = "10px sans-serif";
  const v = value.data;
  if (plot.kind === "series") {
    plot.hist.push([head.tick, v[0]]); if (plot.hist.length > 400) plot.hist.shift();
    drawSeries(g, W, H, plot.hist);
  } else if (plot.kind === "heat") {
    const rows = value.shape[0], cols = v.length / rows; drawHeat(g, W, H, v, rows, cols);
  } else if (plot.kind === "ring") drawRing(g, W, H, v);
  else drawBars(g, W, H, v);
}

// -- parameters ----------------------------------------------------------------------------------
function showParams(msg) {
  const box = $("params"); box.innerHTML = "";
  const grp = state.info.groups.find(x => x.name === msg.group);
  const h = document.createElement("h3"); h.textContent = `${msg.group} (${msg.type_name})`; box.appendChild(h);
  const doc = document.createElement("p"); doc.className = "doc"; doc.textContent = grp ? grp.doc : ""; box.appendChild(doc);
  const out = document.createElement("div"); out.id = "param-result"; box.appendChild(out);
  const t = document.createElement("table");
  for (const r of msg.rows) {
    const tr = document.createElement("tr");
    const val = typeof r.value === "string" ? r.value : JSON.stringify(r.value);
    tr.innerHTML = `<td><b>${r.name}</b><br><small>${r.type}${r.range ? ", " + r.range : ""}</small></td>` +
                   `<td class="doc">${r.doc}${r.fixed ? ` <i>(${r.fixed}: not editable while running)</i>` : ""}</td><td></td>`;
    const inp = document.createElement("input"); inp.value = val; inp.name = r.name; inp.disabled = !!r.fixed;
    inp.dataset.group = msg.group;
    inp.addEventListener("keydown", e => { if (e.key === "Enter") { setParam(msg.group, r.name, inp.value); } e.stopPropagation(); });
    const b = document.createElement("button"); b.textContent = "set"; b.disabled = !!r.fixed;
    b.onclick = () => setParam(msg.group, r.name, inp.value);
    tr.lastChild.append(inp, b); t.appendChild(tr);
  }
  box.appendChild(t);
}

function setParam(group, key, value) { send({ type: "set", group, key, value }); }

function selectGroup(name) {
  state.selected = name;
  addPlot(name);
  send({ type: "params", group: name });
}

function showStatus(msg) {                       // the status line and the controls it sets
  const rep = Object.entries(msg.report || {}).map(([k, v]) => `${k} ${v}`).join("  ");
  $("status").textContent = `tick ${msg.tick}  t ${msg.time} s  ${msg.ticks_per_s} ticks/s  ` +
    `${msg.realtime_factor}× real time  phase ${msg.phase}  lap ${msg.lap}  ${rep}` +
    (msg.paused ? "  [paused]" : "") + (msg.finished ? "  [finished]" : "");
  $("learning").checked = msg.learning;
  const sp = String(msg.speed);
  if (document.activeElement !== $("speed")) {
    if (![...$("speed").options].some(o => o.value === sp)) {
      const o = document.createElement("option"); o.value = sp; o.textContent = `${sp}× real time`; $("speed").appendChild(o);
    }
    $("speed").value = sp;
  }
  const persons = msg.persons.length > 0;
  $("takeover").disabled = !persons;
  $("driver").textContent = !persons ? "watch only (no person trainer)" : msg.driving ? "you drive" : "the robot acts on its own";
  $("driver").className = "badge" + (msg.driving ? " driving" : "");
}

// -- messages from the run -----------------------------------------------------------------------
function onText(msg) {
  if (msg.type === "status") {
    state.status = msg; state.counts.status = (state.counts.status || 0) + 1; state.statusDirty = true;
  } else if (msg.type === "params") showParams(msg);
  else if (msg.type === "set") {
    state.lastSet = msg;
    const r = $("param-result");
    if (r) { r.className = "ok"; r.textContent = `${msg.group}.${msg.key}: ${JSON.stringify(msg.old)} → ${JSON.stringify(msg.new)} from tick ${msg.tick}`; }
    message(`set ${msg.group}.${msg.key} = ${JSON.stringify(msg.new)} (was ${JSON.stringify(msg.old)}) at tick ${msg.tick}`);
    const inp = document.querySelector(`#params input[name="${msg.key}"]`);
    if (inp && inp.dataset.group === msg.group) inp.value = typeof msg.new === "string" ? msg.new : JSON.stringify(msg.new);
  } else if (msg.type === "error") {
    state.lastError = msg;
    const r = $("param-result");
    if (r && msg.for === "set") { r.className = "err"; r.textContent = msg.message; }
    message(msg.message, true);
  }
}

const pending = new Map();                       // view -> latest frame not drawn yet
let drawScheduled = false;

function onFrame(buf) {
  const [head, parts] = unpack(buf);
  state.counts[head.view] = (state.counts[head.view] || 0) + 1;
  if (head.view === "world") state.frames.world = parts;
  pending.set(head.view, [head, parts]);
}

// The page paints on its own clock, at most PAINTS_PER_S times a second, whatever comes in between:
// each paint of a software-rendered page costs the browser far more than drawing the frames.
const PAINTS_PER_S = 8;
setInterval(() => {
  if ((pending.size || state.statusDirty) && !drawScheduled) { drawScheduled = true; requestAnimationFrame(drawPending); }
}, 1000 / PAINTS_PER_S);

function drawPending() {                         // what came in since the last paint, in one paint
  drawScheduled = false;
  if (state.statusDirty) { state.statusDirty = false; showStatus(state.status); }
  for (const [view, [head, parts]] of pending) {
    const t0 = performance.now();
    draw(view, head, parts);
    const k = view.startsWith("group:") ? "group" : view;
    state.drawMs[k] = (state.drawMs[k] || 0) + performance.now() - t0;
  }
  state.paints++;
  pending.clear();
}

function draw(view, head, parts) {
  if (view === "world") {
    parts.driving = state.status && state.status.driving;
    drawWorld($("world"), state.info.world, parts);
  } else if (view === "panorama") {
    drawPanorama($("panorama"), parts);
    $("pano-info").textContent = `${state.info.panorama[0]}` + (parts.points ? `, ${parts.points.shape[0]} points of interest` : "");
  } else if (view === "activity") {
    const a = Array.from(parts.activity.data);
    state.activityMax = state.activityMax ? state.activityMax.map((m, i) => Math.max(m * 0.995, a[i])) : a.slice();
    state.activity = a.map((x, i) => state.activityMax[i] > 1e-12 ? x / state.activityMax[i] : 0);
    state.boxes = drawGraph($("graph"), state.info, state.activity, state.selected);
  } else if (view.startsWith("group:")) {
    const plot = state.plots.find(p => "group:" + p.ref === view);
    if (plot) drawPlot(plot, head, parts.value);
  }
}

// -- the person: keyboard, gamepad, take-over, dead-man -------------------------------------------
const KEYS = { ArrowLeft: "left", a: "left", A: "left", ArrowRight: "right", d: "right", D: "right",
               ArrowUp: "on", w: "on", W: "on", ArrowDown: "on", s: "on", S: "on" };
const held = new Set();
document.addEventListener("keydown", e => {
  if (e.target.tagName === "INPUT" && e.target.type !== "checkbox") return;
  if (KEYS[e.key]) { held.add(e.key); e.preventDefault(); }
});
document.addEventListener("keyup", e => { held.delete(e.key); });
window.addEventListener("blur", () => held.clear());

function command() {
  let active = false, turn = 0;
  for (const k of held) { active = true; if (KEYS[k] === "left") turn += 1; if (KEYS[k] === "right") turn -= 1; }
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  for (const gp of pads || []) {
    if (!gp || !gp.axes || gp.axes.length < 2) continue;
    const x = gp.axes[0], y = gp.axes[1];
    if (Math.hypot(x, y) > 0.25) { active = true; turn = -x; }   // standard mapping: left stick, x to the right
  }
  if ($("takeover").checked) active = true;
  return { active, turn: Math.max(-1, Math.min(1, turn)) };
}

let lastSent = { active: false, turn: 0 }, lastTime = 0;
setInterval(() => {                                // repeated while driving: the server's dead-man rule
  const c = command(), now = performance.now();
  state.drive = c;
  const changed = c.active !== lastSent.active || Math.abs(c.turn - lastSent.turn) > 1e-3;
  if (changed || (c.active && now - lastTime > 100)) {
    send({ type: "drive", active: c.active, turn: c.turn }); lastSent = c; lastTime = now;
  }
}, 40);

// -- start -----------------------------------------------------------------------------------------
async function start() {
  state.info = await (await fetch("/api/info")).json();
  const info = state.info;
  $("name").textContent = info.name;
  document.title = `neurosim live: ${info.name}`;
  if (info.panorama) $("pano-box").hidden = false;
  const list = $("output-list");
  for (const g of info.groups) for (const [o, shape] of Object.entries(g.outputs)) {
    const opt = document.createElement("option"); opt.value = `${g.name}.${o}`;
    opt.textContent = `${g.name}.${o}  [${shape.join("×")}]`; list.appendChild(opt);
  }
  $("add-plot").onclick = () => addPlot(list.value);
  $("pause").onclick = () => send({ type: "pause" });
  $("step").onclick = () => send({ type: "step" });
  $("resume").onclick = () => send({ type: "resume" });
  $("speed").onchange = () => send({ type: "speed", value: $("speed").value });
  $("learning").onchange = () => send({ type: "learning", on: $("learning").checked });
  $("graph").addEventListener("click", e => {
    const r = $("graph").getBoundingClientRect(), x = e.clientX - r.left, y = e.clientY - r.top;
    const sx = $("graph").width / r.width, sy = $("graph").height / r.height;   // canvas pixels per CSS pixel
    for (const [n, [bx, by, w, h]] of Object.entries(state.boxes))
      if (Math.abs(x * sx - bx) < w / 2 && Math.abs(y * sy - by) < h / 2) return selectGroup(n);
  });
  drawWorld($("world"), info.world || {}, null);
  state.boxes = drawGraph($("graph"), info, null, null);
  // plots asked for in the address (?plot=where,vigilance&plot=places.activity): a view to bookmark
  for (const ref of new URLSearchParams(location.search).getAll("plot").flatMap(s => s.split(",")))
    if (ref.trim()) addPlot(ref.trim());
  connect();
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => { state.ws = ws; subscribe(); message("connected"); };
  ws.onmessage = e => typeof e.data === "string" ? onText(JSON.parse(e.data)) : onFrame(e.data);
  ws.onclose = () => { state.ws = null; $("status").textContent = "disconnected (the run has stopped?)"; };
}

start();
