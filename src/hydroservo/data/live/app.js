// The live rig's page: one websocket, four strip charts, the bar and barrier.
"use strict";
const $ = (id) => document.getElementById(id);
const WINDOW_S = 4;             // the strip charts show the last seconds
const CHANNELS = [              // telemetry columns: t, angle, force, dP, current, contact
  ["angle, rad", 1], ["force, lbf", 2], ["load pressure, psi", 3], ["valve current, mA", 4]];
const rig = { running: false, t: 0, force: 0, angle: 0, contact: 0, steady: null,
              barrier: null, status: "idle", rows: 0, lateness: [], messages: [] };
window.rig = rig;               // read by the browser tests

const data = [[], [], [], [], []];
const small = (u, v) => v.map((x) => x === null ? "" : Math.abs(x) < 0.1 && x !== 0 ?
  x.toExponential(2) : x.toPrecision(3));
const plots = CHANNELS.map(([name, col], i) => new uPlot({
  width: 560, height: 170, title: name, scales: { x: { time: false } },
  axes: [{}, { values: small, size: 70 }],
  series: [{ label: "t, s" }, { label: name, stroke: ["#06c", "#c30", "#393", "#96c"][i] }],
}, [data[0], data[i + 1]], $("charts")));

function show(id, text) { $(id).textContent = text; }
function setStatus(text, bad) { rig.status = text; show("status", text);
  $("status").className = bad ? "bad" : ""; }

function draw() {
  const c = $("rig").getContext("2d"), W = 300, H = 170;
  c.clearRect(0, 0, W, H);
  const x0 = 20, y0 = H - 20, L = 240, scale = 40;  // the angles are milliradians: x40
  const bar = (a, colour, width) => { c.strokeStyle = colour; c.lineWidth = width;
    c.beginPath(); c.moveTo(x0, y0);
    c.lineTo(x0 + L * Math.cos(a * scale), y0 - L * Math.sin(a * scale)); c.stroke(); };
  if (rig.barrier !== null) bar(rig.barrier, "#555", 8);
  bar(rig.angle, rig.contact ? "#c30" : "#06c", 4);
  c.fillStyle = "#222"; c.fillText("bar" + (rig.barrier !== null ? " and barrier" : "") +
    " (angles x" + scale + ")", 10, 12);
}

let ws;
function connect() {
  ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onmessage = (ev) => on(JSON.parse(ev.data));
  ws.onclose = () => { if (rig.running) setStatus("connection lost", true); };
}

function on(msg) {
  rig.messages.push(msg.type);
  if (msg.type === "error") { show("error", msg.message); return; }
  if (msg.type === "started") {
    show("error", ""); rig.running = true; rig.barrier = msg.barrier_rad;
    rig.steady = msg.steady_force_expected_lb; data.forEach((d) => d.length = 0);
    rig.lateness = [];
    show("fgreal", msg.fg_realised.toPrecision(4)); show("steady", rig.steady.toFixed(3));
    setStatus(`starting ${msg.scenario} on ${msg.computer} (${msg.params}, ` +
      `${msg.duration_s} s)`);
  } else if (msg.type === "plant") {
    setStatus("running: plant process " + msg.pid);
  } else if (msg.type === "plant_changed") {
    rig.plantChanged = msg.update;
    setStatus(`running: plant parameters changed at update ${msg.update} (its rebuild ` +
      "costs a few missed updates)");
  } else if (msg.type === "fg") {
    rig.steady = msg.steady_force_expected_lb;
    show("fgreal", msg.fg_realised.toPrecision(4)); show("steady", rig.steady.toFixed(3));
  } else if (msg.type === "data") {
    for (const r of msg.rows) {
      for (let i = 0; i < 5; i++) data[i].push(r[i]);
      rig.t = r[0]; rig.angle = r[1]; rig.force = r[2]; rig.contact = r[5];
      rig.lateness.push(r[7]); rig.rows++; rig.missed = r[8]; rig.update = r[9];
    }
    while (data[0].length && data[0][0] < rig.t - WINDOW_S) data.forEach((d) => d.shift());
    plots.forEach((p, i) => p.setData([data[0], data[i + 1]]));
    show("time", rig.t.toFixed(3)); show("force", rig.force.toFixed(3));
    show("angle", rig.angle.toExponential(3)); show("updates", rig.update); show("missed", rig.missed);
    const l = rig.lateness.slice().sort((a, b) => a - b);
    show("late", l.length ? `${l[l.length >> 1].toFixed(1)} / ${
      l[Math.floor(0.99 * (l.length - 1))].toFixed(1)} (sampled)` : "-");
    draw();
  } else if (msg.type === "stopped") {
    rig.running = false; rig.summary = msg;
    const p = msg.pacing, m = msg.metrics;
    show("updates", p.updates); show("missed", p.missed);
    show("late", p.lateness_us.p50 === null ? "not paced" :
      `${p.lateness_us.p50} / ${p.lateness_us.p99}`);
    show("rtt", `${p.round_trip_us.p50} / ${p.round_trip_us.p99}`);
    show("safety", m.safety.fault === "none" ? "no fault" :
      `${m.safety.fault} at update ${m.safety.tripped_at_update} (stop category ${
        m.safety.stop_category})`);
    const bad = !["completed", "stopped"].includes(m.status);
    setStatus(bad ? "ended: " + m.status : m.status, bad);
  }
}

function parseSets(text) {
  const sets = {};
  for (const part of text.split(",").map((s) => s.trim()).filter(Boolean)) {
    const i = part.indexOf("=");
    sets[i < 0 ? part : part.slice(0, i).trim()] = i < 0 ? "" : part.slice(i + 1).trim();
  }
  return sets;
}

async function options() {
  const o = await (await fetch("/api/options")).json();
  for (const [k, v] of Object.entries(o.scenarios))
    $("scenario").add(new Option(`${k}: ${v}`, k));
  for (const k of o.params) $("params").add(new Option(k, k, k === "worn", k === "worn"));
  for (const k of o.faults) $("fault").add(new Option(k, k));
  for (const [k, v] of Object.entries(o.computers)) {
    const opt = new Option(k, k);
    opt.title = v;  // the description on hover: the run box stays narrow
    $("computer").add(opt);
  }
}

$("start").onclick = () => {
  const sets = parseSets($("sets").value);
  if ($("fault").value !== "none") sets.fault = $("fault").value;
  ws.send(JSON.stringify({ type: "start", scenario: $("scenario").value,
    computer: $("computer").value, params: $("params").value,
    duration_s: $("duration").value, FG: $("fg").value, sets }));
};
$("stop").onclick = () => ws.send(JSON.stringify({ type: "stop" }));
$("apply").onclick = () => ws.send(JSON.stringify({ type: "set",
  sets: parseSets($("sets").value) }));
$("setfg").onclick = () => ws.send(JSON.stringify({ type: "set", FG: $("fg").value }));
options(); connect(); draw();
