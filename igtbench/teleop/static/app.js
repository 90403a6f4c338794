// igtbench teleop page: draws the scene the server sends, sends the stick. No external code:
// three.js is vendored in the package and served by igtbench itself.
import * as THREE from "/three.module.min.js";
import { createView } from "/scene.js";

const DEAD_ZONE = 0.15;
const HEARTBEAT_MS = 100;
// [stick axis, direction]; the axes 3-5 (I/K, J/L, U/O) turn a twist's tool, ignored otherwise.
const KEYS = { ArrowUp: [0, 1], ArrowDown: [0, -1], ArrowLeft: [1, 1], ArrowRight: [1, -1],
               KeyA: [2, 1], KeyD: [2, -1], PageUp: [2, 1], PageDown: [2, -1],
               KeyI: [3, 1], KeyK: [3, -1], KeyJ: [4, 1], KeyL: [4, -1], KeyU: [5, 1], KeyO: [5, -1] };
const $ = (id) => document.getElementById(id);

let ws = null, hello = null, state = null, role = "watcher";
let seq = 0, stick = [0, 0, 0], lastSent = 0, source = "keyboard";
let stickAxes = 3;  // the task's axes: 6 for a twist (hello)
const held = new Set();
let pendingChange = null;  // {seq, t}: a changed stick waiting for the state that applied it
// Latency samples (ms) of changed commands: round trip to the state that applied them, the time
// the command waited on the server for its tick, and the server's tick work.
window.igtLatency = [];
let introShown = false;

// ------------------------------------------------------------------ connection

function connect() {
  // Beyond loopback the server needs the token of the page's own address (?token=...).
  const token = new URLSearchParams(location.search).get("token");
  ws = new WebSocket(`ws://${location.host}/ws` + (token ? `?token=${encodeURIComponent(token)}` : ""));
  ws.onopen = () => { $("connection").textContent = "connected"; };
  ws.onclose = () => { $("connection").textContent = "disconnected - reload the page to reconnect"; role = "watcher"; };
  ws.onmessage = (ev) => {
    const msg = JSON.parse(ev.data);
    if (msg.type === "hello") onHello(msg);
    else if (msg.type === "role") setRole(msg.role);
    else if (msg.type === "state") onState(msg);
  };
}

function send(obj) { if (ws && ws.readyState === 1 && role === "driver") ws.send(JSON.stringify(obj)); }

function sendStick(changed) {
  seq += 1;
  if (changed) pendingChange = { seq, t: performance.now() };
  send({ type: "stick", axes: stick, seq });
  lastSent = performance.now();
}

let mustRelease = false;  // took over while holding a key: nothing is sent until the stick is at zero

function setRole(r) {
  if (r === "driver" && role !== "driver" && keyStick().some((v) => v !== 0)) mustRelease = true;
  role = r;
  $("role").textContent = r === "driver" ? "You are driving." : "Watching: another tab drives (read-only).";
  $("role").className = r === "driver" ? "" : "muted";
  for (const b of document.querySelectorAll("button")) b.disabled = r !== "driver";
}

// ------------------------------------------------------------------ input

function keyStick() {
  const s = new Array(stickAxes).fill(0);
  for (const code of held) {
    const k = KEYS[code];
    if (k && k[0] < stickAxes) s[k[0]] = Math.max(-1, Math.min(1, s[k[0]] + k[1]));
  }
  return s;
}

function padStick() {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  for (const p of pads) {
    if (!p || p.axes.length < 2) continue;
    const dz = (v) => (Math.abs(v) < DEAD_ZONE ? 0 : Math.sign(v) * (Math.abs(v) - DEAD_ZONE) / (1 - DEAD_ZONE));
    let s;
    if (stickAxes === 6) {  // a twist: left stick and d-pad up/down move the tool, right stick and d-pad left/right turn it
      const b = (i) => (p.buttons[i] && p.buttons[i].pressed ? 1 : 0);
      const r = p.axes.length >= 4 ? [p.axes[3], p.axes[2]] : [0, 0];
      s = [dz(-p.axes[1]), dz(-p.axes[0]), b(12) - b(13), dz(-r[0]), dz(-r[1]), b(14) - b(15)];
    } else {
      const z = p.axes.length >= 4 ? p.axes[2] : 0;
      s = [dz(-p.axes[1]), dz(-p.axes[0]), dz(-z)];
    }
    if (s.some((v) => v !== 0)) return s;
  }
  return null;
}

function updateStick() {
  const pad = padStick();
  let next = pad || keyStick();
  source = pad ? "gamepad" : "keyboard";
  if (mustRelease && next.every((v) => v === 0)) mustRelease = false;
  if (mustRelease) next = new Array(stickAxes).fill(0);  // the server too ignores a stick held through the hand-over
  const changed = next.some((v, i) => v !== stick[i]);
  stick = next.map((v) => Math.round(v * 1000) / 1000);
  if (changed || performance.now() - lastSent >= HEARTBEAT_MS) sendStick(changed);
  if (role === "driver") $("stick").textContent = mustRelease ? "release the keys to drive" : stick.map((v) => v.toFixed(2)).join(" ");
  $("input").textContent = source;
}

window.addEventListener("keydown", (e) => {
  if (KEYS[e.code]) { held.add(e.code); e.preventDefault(); updateStick(); return; }
  if (e.repeat) return;
  if (e.code === "KeyR" && hello && hello.mode === "drive") send({ type: "reset" });
  if (e.code === "KeyP" && hello && hello.mode === "drive") togglePause();
  if ((e.code === "Enter" || e.code === "NumpadEnter" || e.key === "Enter") && hello && hello.mode === "study") {
    e.preventDefault();  // not also a click of the focused button
    studyButton();
  }
});
window.addEventListener("keyup", (e) => { if (KEYS[e.code]) { held.delete(e.code); e.preventDefault(); updateStick(); } });
window.addEventListener("blur", () => { held.clear(); updateStick(); });
setInterval(updateStick, 20);

function togglePause() {
  const paused = !(state && state.status.phase === "paused");
  send({ type: "pause", paused });
}

function studyButton() {
  if (!state || !introShown) return;
  const ph = state.status.phase;
  if (ph === "ready") send({ type: "start" });
  else if (ph === "ended" && !state.busy) send({ type: "next" });
}

// ------------------------------------------------------------------ messages

function onHello(msg) {
  hello = msg;
  setRole(msg.role);
  if (msg.task && msg.task.kind !== "angular_velocity") {  // an arm: the keys move its tool point
    document.querySelectorAll(".task-axis").forEach((el, i) => { el.textContent = `move the tool along ${"xyz"[i]}`; });
  }
  stickAxes = msg.task && msg.task.kind === "twist" ? 6 : 3;
  stick = new Array(stickAxes).fill(0);
  $("twist-keys").classList.toggle("hidden", stickAxes !== 6);
  $("controller").textContent = msg.mode === "study" ? "-" : msg.controller;
  const tb = $("joints").querySelector("tbody");
  tb.innerHTML = "";
  msg.joints.forEach((name, j) => {
    const tr = document.createElement("tr");
    tr.innerHTML = `<td>${name}</td><td id="q${j + 1}">-</td>`;
    tb.appendChild(tr);
  });
  $("drive-controls").classList.toggle("hidden", msg.mode !== "drive");
  $("study-panel").classList.toggle("hidden", msg.mode !== "study");
  if (msg.mode === "study") {
    const s = msg.study;
    $("intro-id").textContent = s.participant_id;
    $("intro-tol").textContent = s.tolerance_deg.toFixed(1);
    $("intro-hold").textContent = s.hold_s;
    $("intro-max").textContent = s.max_duration_s;
    $("intro-trials").textContent = s.trials;
    $("intro-resume").textContent = s.resumed_at > 0 ? ` (you resume at trial ${s.resumed_at + 1})` : "";
    $("intro").classList.toggle("hidden", msg.role !== "driver");
    introShown = msg.role !== "driver";
  } else {
    introShown = true;
  }
}

function onState(msg) {
  state = msg;
  const now = performance.now();
  if (pendingChange && msg.ack >= pendingChange.seq) {
    if (msg.ack === pendingChange.seq && msg.wait_ms !== null)
      window.igtLatency.push({ rtt_ms: now - pendingChange.t, wait_ms: msg.wait_ms, server_ms: msg.server_ms });
    pendingChange = null;
  }
  const d = msg.distance_m, dmin = hello ? hello.d_min_m : 0.025;
  $("distance").textContent = `${(100 * d).toFixed(1)} cm`;
  $("distance-box").className = "readout" + (d <= dmin ? " danger" : d <= 2 * dmin ? " near" : "");
  $("collided").textContent = msg.collided ? "a collision was counted in this run" : "";
  msg.q.forEach((v, j) => { const el = $(`q${j + 1}`); if (el) el.textContent = (v * 180 / Math.PI).toFixed(1); });
  $("step-ms").textContent = `${msg.step_ms.toFixed(1)} ms`;
  showHonestStatus(msg);
  $("elapsed").textContent = `${msg.status.elapsed_s.toFixed(1)} s`;
  if (hello && hello.mode === "drive") $("pause").textContent = msg.status.phase === "paused" ? "Resume (P)" : "Pause (P)";
  if (hello && hello.mode === "study") showStudy(msg);
  draw();
}

function showHonestStatus(msg) {
  // What the controller and the server really did in this run: braking, QP fallbacks and
  // failures, the solvers' console lines, dropped and invalid messages.
  const q = msg.solver || {}, srv = msg.server || {}, con = srv.solver_messages || {};
  // Only a running loop moves the robot: a trial at its end or a paused drive is at rest.
  const moving = msg.moving && msg.status.phase === "running";
  $("motion").textContent = msg.braking ? (moving ? "braking" : "at rest") : (moving ? "moving" : "at rest");
  $("motion").className = msg.braking && moving ? "warn" : "";
  if (role !== "driver" && msg.stick) $("stick").textContent = msg.stick.map((v) => v.toFixed(2)).join(" ") + " (the driver's)";
  const fb = q.fallbacks || 0, fail = q.failures || 0;
  $("qp").textContent = `${fb} fallback${fb === 1 ? "" : "s"}, ${fail} failed` + (q.last_failure ? " (braking)" : q.last_fallback ? " (now)" : "");
  $("qp").className = fail > 0 ? "bad" : fb > 0 ? "warn" : "";
  $("solver-lines").textContent = `${con.homotopy || 0} homotopy, ${(con.errors || 0) + (con.warnings || 0) + (con.other || 0)} other`;
  $("dropped").textContent = `${srv.dropped || 0} dropped, ${srv.ignored || 0} invalid`;
}

function showStudy(msg) {
  const s = msg.status, total = hello.study.trials;
  $("controller").textContent = s.label;
  $("trial").textContent = `${Math.min(s.number + 1, total)} of ${total}`;
  $("error").textContent = `${s.error_deg.toFixed(1)}\u00b0` + (s.within ? " (within)" : "");
  $("start").classList.toggle("hidden", s.phase !== "ready");
  $("next").classList.toggle("hidden", s.phase !== "ended");
  $("next").disabled = role !== "driver" || msg.busy;
  const res = $("result"), banner = $("banner");
  if (s.phase === "ended" && s.result) {
    const r = s.result;
    res.className = r.reached ? "reached" : "timeout";
    res.innerHTML = (r.reached ? `<strong>Target reached</strong> in ${r.time_to_target_s.toFixed(1)} s`
                               : `<strong>Time limit</strong> (${r.duration_s.toFixed(0)} s), ${r.final_error_deg.toFixed(1)}\u00b0 to go`)
      + `<br>closest distance ${(100 * r.min_distance_m).toFixed(1)} cm` + (r.collided ? "; <strong>collision counted</strong>" : "");
    banner.textContent = r.reached ? "Trial over: target reached" : "Trial over: time limit";
    banner.classList.remove("hidden");
  } else if (s.phase === "ended") {
    res.className = ""; res.textContent = "saving ..."; banner.classList.add("hidden");
  } else if (s.phase === "ready") {
    res.className = "hidden";
    banner.textContent = `Trial ${s.number + 1}: controller ${s.label} - press Start`;
    banner.classList.remove("hidden");
  } else {
    res.className = "hidden"; banner.classList.add("hidden");
  }
  $("done").classList.toggle("hidden", s.phase !== "done");
}

$("reset").onclick = () => send({ type: "reset" });
$("pause").onclick = togglePause;
$("start").onclick = () => send({ type: "start" });
$("next").onclick = () => send({ type: "next" });
// Buttons are not focus targets: Enter and Space belong to the study's keys, never to a button.
for (const b of document.querySelectorAll("button")) b.addEventListener("mousedown", (e) => e.preventDefault());
$("intro-ok").onclick = () => { $("intro").classList.add("hidden"); introShown = true; };

// ------------------------------------------------------------------ renderer
// three.js with a depth buffer (scene.js, the same view as the replays of igtbench view).

let view = null;
const canvas = $("scene");

function draw() {
  if (!hello || !state) return;
  if (!view) {
    view = createView(THREE, canvas, { hulls: hello.hulls, obstacles: hello.obstacles, ee_link: hello.ee_link });
    window.igtView = view;
    view.update(state);
    view.frame();
  }
  view.update(state);
  view.render();
  window.igtLastPair = state.pair;
  $("overlay-text").textContent = `t = ${state.status.elapsed_s.toFixed(1)} s   d = ${(100 * state.distance_m).toFixed(1)} cm`;
}

connect();
