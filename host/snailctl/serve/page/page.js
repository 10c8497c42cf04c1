// The bench page: one websocket (JSON-RPC 2.0), the robot, its pulses and Va(phi) drawn as frames arrive.
"use strict";
const bench = window.bench = { state: {}, frames: [], notifications: 0, framesSeen: 0, rpcId: 0, pending: new Map(),
                               states: [], lastEstop: null };
const HISTORY_S = 10;                 // pulses shown: the last 10 s of board time
const FOOT_COLOURS = ["#d62728", "#2ca02c", "#1f77b4"];   // foot 1 red, foot 2 green, foot 3 blue (the paper's)
const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.search).get("token");
const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/websocket` +
                         (token ? `?token=${encodeURIComponent(token)}` : ""));

function call(method, params) {
  const id = ++bench.rpcId;
  ws.send(JSON.stringify({ jsonrpc: "2.0", method, params: params || {}, id }));
  return new Promise((resolve, reject) => bench.pending.set(id, { resolve, reject }));
}

function say(text) { $("message").textContent = text || ""; }
function act(method, params) { return call(method, params).then((r) => { say(""); return r; }, (e) => say(e.message)); }

ws.onopen = () => {
  call("server.info").then((info) => { $("port").textContent = info.port; });
  call("bench.subscribe").then((full) => { apply(full, []); });
};
ws.onclose = () => { $("state").textContent = "disconnected"; say("the server closed the connection"); };
ws.onmessage = (event) => {
  const msg = JSON.parse(event.data);
  if (msg.method === "notify_state_update") {
    bench.notifications++;
    const [changes] = msg.params;
    const frames = changes.frames || [];
    delete changes.frames;
    apply(changes, frames);
  } else if (msg.id !== undefined && bench.pending.has(msg.id)) {
    const p = bench.pending.get(msg.id);
    bench.pending.delete(msg.id);
    if (msg.error) p.reject(new Error(msg.error.message)); else p.resolve(msg.result);
  }
};

function apply(changes, frames) {
  if (changes.state) bench.states.push([changes.board_time_s, changes.state]);   // every change of state seen
  Object.assign(bench.state, changes);
  for (const f of frames) bench.frames.push(f);
  bench.framesSeen += frames.length;
  const now = bench.state.board_time_s || 0;
  while (bench.frames.length && bench.frames[0][0] < now - HISTORY_S) bench.frames.shift();
  const s = bench.state;
  $("state").textContent = s.state || "-";
  $("board-time").textContent = (s.board_time_s ?? 0).toFixed(2);
  $("feet").textContent = s.feet_mm ? s.feet_mm.map((x) => x.toFixed(2)).join(", ") : "-";
  $("feet-source").textContent = s.feet_source || "-";
  $("lengths").textContent = s.lengths_mm ? s.lengths_mm.map((x) => x.toFixed(1)).join(", ") : "-";
  if (s.motion) {
    $("phase").textContent = s.motion.phase_s.toFixed(2);
    $("period").textContent = s.motion.period_s.toFixed(2);
    $("va").textContent = s.motion.va_mm_s.toFixed(3);
    if (changes.motion && changes.motion.curve) {
      const va = changes.motion.curve.va_mm_s, top = Math.max(...va.map(Math.abs));
      const slider = $("speed");
      slider.min = (-top).toFixed(2); slider.max = top.toFixed(2);
    }
  }
  dirty = true;
}

// Drawing: at most once an animation frame, and only when something changed.
let dirty = true;
function draw() {
  if (dirty) { dirty = false; drawRobot(); drawPulses(); drawCurve(); }
  requestAnimationFrame(draw);
}
requestAnimationFrame(draw);

function drawRobot() {
  const c = $("robot"), g = c.getContext("2d"), feet = bench.state.feet_mm;
  g.clearRect(0, 0, c.width, c.height);
  g.fillStyle = "#999"; g.fillRect(0, 100, c.width, 6);            // the rail
  if (!feet) return;
  const mid = feet[1], scale = c.width / 400;                       // 400 mm across, foot 2 centred
  const x = (mm) => c.width / 2 + (mm - mid) * scale;
  g.strokeStyle = "#555"; g.lineWidth = 4;
  g.beginPath(); g.moveTo(x(feet[0]), 70); g.lineTo(x(feet[2]), 70); g.stroke();   // the body over L1 and L2
  feet.forEach((f, i) => {
    g.fillStyle = FOOT_COLOURS[i];
    g.fillRect(x(f) - 14, 62, 28, 38);
    g.fillStyle = "#000"; g.font = "12px sans-serif"; g.fillText(`foot ${i + 1}`, x(f) - 18, 125);
  });
  g.fillStyle = "#000"; g.fillText(`x2 = ${mid.toFixed(2)} mm`, 8, 20);
}

function drawPulses() {
  const c = $("pulses"), g = c.getContext("2d"), f = bench.frames;
  g.clearRect(0, 0, c.width, c.height);
  if (!f.length) return;
  const t1 = f[f.length - 1][0], t0 = t1 - HISTORY_S, lo = 700, hi = 2300;
  const x = (t) => (t - t0) / HISTORY_S * c.width, y = (us) => c.height - (us - lo) / (hi - lo) * c.height;
  [[1, "#d62728"], [2, "#1f77b4"]].forEach(([k, colour]) => {
    g.strokeStyle = colour; g.lineWidth = 1.5; g.beginPath();
    f.forEach((row, i) => { if (row[k] > 0) (i ? g.lineTo : g.moveTo).call(g, x(row[0]), y(row[k])); });
    g.stroke();
  });
}

function drawCurve() {
  const c = $("curve"), g = c.getContext("2d"), m = bench.state.motion;
  g.clearRect(0, 0, c.width, c.height);
  if (!m || !m.curve) return;
  const ph = m.curve.phase_s, va = m.curve.va_mm_s, cycle = m.cycle_s;
  const top = Math.max(1e-9, ...va.map(Math.abs)) * 1.1;
  const x = (p) => p / cycle * c.width, y = (v) => c.height / 2 - v / top * (c.height / 2 - 6);
  g.strokeStyle = "#ccc"; g.beginPath(); g.moveTo(0, y(0)); g.lineTo(c.width, y(0)); g.stroke();
  g.strokeStyle = "#333"; g.lineWidth = 1.5; g.beginPath();
  ph.forEach((p, i) => (i ? g.lineTo : g.moveTo).call(g, x(p), y(va[i])));
  g.stroke();
  g.fillStyle = m.playing ? "#d62728" : "#888";
  g.beginPath(); g.arc(x(m.phase_s), y(m.va_mm_s), 6, 0, 2 * Math.PI); g.fill();
}

// Controls. EMERGENCY STOP acts on the press, with no confirmation.
function estop(event) { if (event) event.preventDefault(); call("bench.emergency_stop").then((r) => { bench.lastEstop = r; say(`stopped: ${r.state}`); },
                                                         (e) => say(e.message)); }
$("estop").addEventListener("pointerdown", estop);
$("estop").addEventListener("keydown", (e) => { if (e.key === "Enter" || e.key === " ") estop(e); });
$("release").addEventListener("click", () => act("motion.release"));
$("stop").addEventListener("click", () => act("motion.stop"));
const slider = $("speed");
slider.addEventListener("input", () => { $("speed-out").textContent = Number(slider.value).toFixed(2); });
slider.addEventListener("change", () => act("motion.set_speed", { speed_mm_s: Number(slider.value) }));
function setSpeed(v) {
  v = Math.max(Number(slider.min), Math.min(Number(slider.max), v));
  slider.value = v; $("speed-out").textContent = v.toFixed(2);
  return act("motion.set_speed", { speed_mm_s: Number(slider.value) });
}
$("forward").addEventListener("click", () => setSpeed(Math.abs(Number(slider.value)) || Number(slider.max)));
$("backward").addEventListener("click", () => setSpeed(-(Math.abs(Number(slider.value)) || Number(slider.max))));
document.addEventListener("keydown", (e) => {
  if (e.target === slider && e.key.startsWith("Arrow")) return;   // the slider's own keys
  const step = (Number(slider.max) - Number(slider.min)) / 10;
  if (e.key === "Escape") estop(e);
  else if (e.key === "ArrowRight") setSpeed(Math.abs(Number(slider.value)) || Number(slider.max));
  else if (e.key === "ArrowLeft") setSpeed(-(Math.abs(Number(slider.value)) || Number(slider.max)));
  else if (e.key === "ArrowUp") setSpeed(Number(slider.value) + Math.sign(Number(slider.value) || 1) * step);
  else if (e.key === "ArrowDown") setSpeed(Number(slider.value) - Math.sign(Number(slider.value) || 1) * step);
  else if (e.key === " ") { e.preventDefault(); act("motion.stop"); }
  else if (e.key === "r") act("motion.release");
  else return;
  e.preventDefault();
});
