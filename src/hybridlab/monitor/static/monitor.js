// The hybridlab monitor page: reads /stream (server-sent events) and draws.
// Everything received is kept in window.monitor, which the plots draw from.
"use strict";

const monitor = {
  header: null, t: [], series: {}, error: [], rms: [], sx: [], sy: [],
  fei: [], feiNow: null, limits: [], histogram: null, overruns: null, ticks: null,
  events: [], time: 0, samples: 0, finished: false, updates: 0,
};
window.monitor = monitor;

const COLOURS = { target: "#222", command: "#3b7dd8", measured: "#e0592a" };
const plots = {};
const $ = (id) => document.getElementById(id);

function plotWidth(id) {
  return Math.max(300, $(id).parentElement.clientWidth - 30);
}

function makePlot(id, series, yLabel, height) {
  const opts = {
    width: plotWidth(id), height: height,
    scales: { x: { time: false } },
    series: [{ label: "t [s]" }, ...series],
    axes: [{ label: "time [s]" }, { label: yLabel, size: 60 }],
  };
  const data = [[], ...series.map(() => [])];
  return new uPlot(opts, data, $(id));
}

function start(header) {
  monitor.header = header;
  document.title = `hybridlab monitor: ${header.title}`;
  $("title").textContent = `hybridlab monitor: ${header.title}`;
  for (const c of header.key) monitor.series[c.name] = [];
  const unit = header.unit;
  $("key-unit").textContent = `[${unit}]`;
  plots.key = makePlot("key-plot",
    header.key.map((c) => ({ label: `${c.name} (${c.role})`, stroke: COLOURS[c.role], width: 1.2 })),
    unit, 260);
  plots.error = makePlot("error-plot", [
    { label: "error x_m − r", stroke: "#b3261e", width: 1 },
    { label: "running RMS", stroke: "#222", width: 1.5 },
  ], unit, 200);
  plots.delay = makePlot("delay-plot", [{ label: "FEI delay [ms]", stroke: "#3b7dd8", width: 1.5 }],
    "ms", 180);
  $("fei-window").textContent = `(last ${header.fei_window} s)`;
  $("subspace-note").textContent =
    `${header.measured} against ${header.reference}; dashed: perfect tracking`;
  const tbody = $("last-values").querySelector("tbody");
  for (const c of header.key) {
    const row = tbody.insertRow();
    row.insertCell().textContent = c.name;
    row.insertCell().textContent = c.role;
    const cell = row.insertCell();
    cell.className = "last-value";
    cell.dataset.channel = c.name;
  }
  const bars = $("limits");
  for (const lim of header.limits) {
    const div = document.createElement("div");
    div.className = "bar";
    div.dataset.limit = lim.name;
    div.innerHTML = `<div class="label"></div><div class="track"><div class="fill"></div>` +
      `<div class="peak"></div></div>`;
    bars.appendChild(div);
  }
  if (!header.limits.length) bars.textContent = "this run has no value limits";
}

function push(target, values) {
  for (const v of values) target.push(v);
}

function fmt(v, digits) {
  return v === null || v === undefined ? "–" : Number(v).toPrecision(digits || 4);
}

function update(u) {
  monitor.updates += 1;
  push(monitor.t, u.t);
  for (const name in u.series) push(monitor.series[name], u.series[name]);
  push(monitor.error, u.error);
  push(monitor.rms, u.rms);
  push(monitor.sx, u.subspace.x);
  push(monitor.sy, u.subspace.y);
  push(monitor.fei, u.delays);
  if (u.fei) monitor.feiNow = u.fei;
  monitor.limits = u.limits;
  monitor.histogram = u.histogram;
  monitor.overruns = u.overruns;
  monitor.ticks = u.ticks;
  monitor.events = u.events;
  monitor.time = u.time;
  monitor.samples = u.samples;
  monitor.finished = u.finished;
  draw();
}

function draw() {
  const h = monitor.header;
  $("clock").textContent = `${monitor.time.toFixed(2)} s of ${h.duration.toFixed(2)} s`;
  plots.key.setData([monitor.t, ...h.key.map((c) => monitor.series[c.name])]);
  plots.error.setData([monitor.t, monitor.error, monitor.rms]);
  plots.delay.setData([monitor.fei.map((f) => f.time), monitor.fei.map((f) => f.delay_ms)]);
  for (const cell of document.querySelectorAll(".last-value")) {
    const s = monitor.series[cell.dataset.channel];
    const v = s.length ? s[s.length - 1] : null;
    cell.dataset.value = v === null ? "" : String(v);
    cell.textContent = fmt(v, 5);
  }
  const f = monitor.feiNow;
  $("fei-a").textContent = f ? fmt(f.A, 4) : "–";
  $("fei-delay").textContent = f ? `${fmt(f.delay_ms, 4)} ms` : "–";
  $("fei-f").textContent = f ? `${fmt(f.f_eq, 4)} Hz` : "–";
  drawLimits();
  drawSubspace();
  drawHistogram();
  const list = $("events");
  list.replaceChildren(...monitor.events.map((e) => {
    const li = document.createElement("li");
    li.dataset.kind = e.kind;
    li.innerHTML = `<span class="time"></span> <span class="kind"></span>: <span class="msg"></span>`;
    li.querySelector(".time").textContent = `${e.time.toFixed(3)} s`;
    li.querySelector(".kind").textContent = e.kind;
    li.querySelector(".msg").textContent = e.message;
    return li;
  }));
}

function drawLimits() {
  const h = monitor.header;
  monitor.limits.forEach((m, i) => {
    const div = document.querySelector(`.bar[data-limit="${CSS.escape(m.name)}"]`);
    if (!div) return;
    const lim = h.limits[i];
    div.dataset.margin = String(m.margin);
    div.dataset.peak = String(m.peak);
    div.dataset.value = String(m.value);
    div.querySelector(".label").textContent =
      `${m.name}: ${fmt(m.value, 3)} ${lim.unit} of ${fmt(lim.limit, 3)} ${lim.unit} ` +
      `(${(100 * m.margin).toFixed(1)} %, peak ${(100 * m.peak).toFixed(1)} %)`;
    const fill = div.querySelector(".fill");
    fill.style.width = `${Math.min(100, 100 * m.margin)}%`;
    fill.className = "fill" + (m.margin >= 1 ? " over" : m.margin >= 0.8 ? " near" : "");
    div.querySelector(".peak").style.left = `${Math.min(100, 100 * m.peak)}%`;
  });
}

function drawSubspace() {
  const c = $("subspace");
  const g = c.getContext("2d");
  const w = c.width, ht = c.height, pad = 30;
  g.clearRect(0, 0, w, ht);
  let span = 0;
  for (let i = 0; i < monitor.sx.length; i++) {
    const x = monitor.sx[i], y = monitor.sy[i];
    if (x !== null && y !== null) span = Math.max(span, Math.abs(x), Math.abs(y));
  }
  span = span || 1;
  const px = (v) => pad + (v / span + 1) / 2 * (w - 2 * pad);
  const py = (v) => ht - pad - (v / span + 1) / 2 * (ht - 2 * pad);
  g.strokeStyle = "#ccc"; g.strokeRect(pad, pad, w - 2 * pad, ht - 2 * pad);
  g.setLineDash([4, 4]); g.strokeStyle = "#888";
  g.beginPath(); g.moveTo(px(-span), py(-span)); g.lineTo(px(span), py(span)); g.stroke();
  g.setLineDash([]); g.strokeStyle = "#e0592a"; g.beginPath();
  let drawing = false;
  for (let i = 0; i < monitor.sx.length; i++) {
    const x = monitor.sx[i], y = monitor.sy[i];
    if (x === null || y === null) { drawing = false; continue; }
    if (drawing) g.lineTo(px(x), py(y)); else g.moveTo(px(x), py(y));
    drawing = true;
  }
  g.stroke();
  g.fillStyle = "#444"; g.font = "11px sans-serif";
  g.fillText(`±${span.toPrecision(3)} ${monitor.header.unit}`, pad, pad - 8);
}

function drawHistogram() {
  const c = $("histogram");
  const g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  $("overruns").textContent = monitor.overruns === null ? "–" : String(monitor.overruns);
  $("ticks").textContent = monitor.ticks === null ? "–" : String(monitor.ticks);
  const counts = monitor.histogram;
  g.fillStyle = "#444"; g.font = "11px sans-serif";
  if (!counts) { g.fillText("no tick timing (not a real-time run)", 10, 20); return; }
  const edges = monitor.header.histogram_edges_us;
  const pad = 24, n = counts.length, bw = (c.width - 2 * pad) / n;
  const top = Math.max(1, ...counts.map((k) => Math.log10(k + 1)));
  counts.forEach((k, i) => {
    const hgt = Math.log10(k + 1) / top * (c.height - 2 * pad);
    g.fillStyle = i === n - 1 ? "#b3261e" : "#3b7dd8";
    g.fillRect(pad + i * bw + 1, c.height - pad - hgt, bw - 2, hgt);
  });
  g.fillStyle = "#444";
  g.fillText("0", pad, c.height - 8);
  g.fillText(`${edges[edges.length - 1].toFixed(0)} µs = dt`, pad + (n - 1) * bw - 40, c.height - 8);
  g.fillText("lateness (log count); red: later than dt", pad, 14);
}

const source = new EventSource("/stream");
source.addEventListener("header", (e) => start(JSON.parse(e.data)));
source.addEventListener("update", (e) => {
  update(JSON.parse(e.data));
  $("state").textContent = monitor.finished ? "recording complete" : "live";
});
source.addEventListener("end", () => {
  source.close();
  $("state").textContent = "the run is over: the page shows its last state";
  $("state").className = "ended";
});
source.onerror = () => {
  if (!monitor.finished) { $("state").textContent = "connection lost"; $("state").className = "lost"; }
};

$("stop-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  const answer = $("stop-answer");
  const response = await fetch("/stop", {
    method: "POST", headers: { "Content-Type": "application/json" },
    body: JSON.stringify({ token: $("token").value }),
  });
  const body = await response.json();
  answer.dataset.status = String(response.status);
  answer.className = response.ok ? "" : "refused";
  answer.textContent = response.ok ? "stopping: the run ramps down" : body.error;
});

window.addEventListener("resize", () => {
  for (const [name, id] of [["key", "key-plot"], ["error", "error-plot"], ["delay", "delay-plot"]]) {
    if (plots[name]) plots[name].setSize({ width: plotWidth(id), height: plots[name].height });
  }
});
