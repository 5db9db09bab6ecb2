"use strict";
// The supervisor's page: plain JS over the service's JSON API (no build step).
const $ = (id) => document.getElementById(id);
const COLORS = { ".": "#f4f4f4", "#": "#333333", X: "#c0392b", c: "#e6b85c", s: "#7fb3d5" };
const state = { layers: null, plan: null, previewed: null, pendingIri: null, run: null };
window.intero = state; // for the browser test and for curious supervisors

function status(text) { $("status").textContent = text; }
function token() { return $("token").value.trim(); }
function site() { return $("site").value.trim(); }

async function api(method, path, body, needsToken) {
  const headers = {};
  if (body !== undefined) headers["Content-Type"] = "application/json";
  if (needsToken && token()) headers["Authorization"] = "Bearer " + token();
  const r = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await r.text();
  const data = text ? JSON.parse(text) : null;
  if (!r.ok) throw new Error((data && (data.message || JSON.stringify(data.detail))) || r.statusText);
  return data;
}

function record() {
  const rec = { text: $("rationale").value };
  if (site()) rec.site = site();
  return rec;
}

function cell(text) { return text.split(",").map((v) => parseInt(v.trim(), 10)); }

function draw() {
  const canvas = $("map"), ctx = canvas.getContext("2d");
  const L = state.layers;
  if (!L) return;
  const size = Math.max(1, Math.floor(Math.min(canvas.width / L.cols, canvas.height / L.rows)));
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  for (let r = 0; r < L.rows; r++) {
    const row = L.cells[r];
    for (let c = 0; c < L.cols; c++) {
      ctx.fillStyle = COLORS[row[c]] || "#f0f";
      ctx.fillRect(c * size, r * size, size, size);
    }
  }
  if (state.plan) {
    const colours = ["#27ae60", "#1f618d"];
    state.plan.robots.forEach((robot, i) => {
      ctx.fillStyle = colours[i % colours.length];
      for (const [r, c] of robot.path) ctx.fillRect(c * size, r * size, size, size);
    });
  }
  state.drawn = (state.drawn || 0) + 1;
}

async function loadLayers() {
  state.layers = await api("GET", "/sites/layers?site=" + encodeURIComponent(site()));
  draw();
}

async function plan() {
  const body = { site: site(), use_knowledge: $("use-knowledge").checked };
  if ($("start2").value.trim() && $("goal2").value.trim()) {
    body.robots = [
      { id: "robot-1", start: cell($("start").value), goal: cell($("goal").value) },
      { id: "robot-2", start: cell($("start2").value), goal: cell($("goal2").value) },
    ];
  } else {
    body.start = cell($("start").value);
    body.goal = cell($("goal").value);
  }
  state.plan = await api("POST", "/plan", body);
  $("plan-summary").textContent = state.plan.robots
    .map((r) => `${r.id}: ${r.path.length} cells, arrival ${r.times[r.times.length - 1].toFixed(1)} s`)
    .join("; ") + ` (makespan ${state.plan.makespan.toFixed(1)} s)`;
  const list = $("explanation");
  list.replaceChildren();
  for (const e of state.plan.explanation) {
    const li = document.createElement("li");
    li.textContent = [e.label || e.iri, e.category, e.role, e.source_text ? `“${e.source_text}”` : ""]
      .filter(Boolean).join(" · ");
    list.appendChild(li);
  }
  draw();
}

// The distance/alert chart of a run: robot-robot distances, each robot's distance to the
// nearest obstacle, the alert threshold and the alert spans, over time.
function drawDistance() {
  const canvas = $("distance"), ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const run = state.run;
  if (!run) return;
  const s = run.series, pad = 28, W = canvas.width - pad - 6, H = canvas.height - pad - 6;
  const lines = [
    ...Object.entries(s.distances_m).map(([k, v]) => ({ name: k.replace("|", " – "), v, colour: "#2c3e50", dash: [] })),
    ...Object.entries(s.obstacle_m || {}).map(([k, v]) => ({ name: `${k} – obstacle`, v, colour: "#e67e22", dash: [4, 3] })),
  ];
  const tmax = Math.max(1e-9, s.t[s.t.length - 1] || 0);
  const dmax = Math.max(s.threshold_m * 1.5, ...lines.flatMap((l) => l.v));
  const x = (t) => pad + (t / tmax) * W, y = (d) => 6 + H - (d / dmax) * H;
  ctx.fillStyle = "rgba(231, 76, 60, .3)";
  for (const [a, b] of s.alerts) ctx.fillRect(x(a), 6, Math.max(1, x(b) - x(a)), H);
  ctx.strokeStyle = "#999"; ctx.lineWidth = 1; ctx.setLineDash([]);
  ctx.strokeRect(pad, 6, W, H);
  ctx.fillStyle = "#333"; ctx.font = "10px sans-serif";
  ctx.fillText(`${dmax.toFixed(1)} m`, 0, 14); ctx.fillText("0", pad - 10, 6 + H);
  ctx.fillText(`${tmax.toFixed(0)} s`, pad + W - 24, canvas.height - 4);
  ctx.strokeStyle = "#e74c3c"; ctx.setLineDash([6, 4]);
  ctx.beginPath(); ctx.moveTo(pad, y(s.threshold_m)); ctx.lineTo(pad + W, y(s.threshold_m)); ctx.stroke();
  for (const l of lines) {
    ctx.strokeStyle = l.colour; ctx.setLineDash(l.dash); ctx.lineWidth = 1.5;
    ctx.beginPath();
    l.v.forEach((d, i) => (i ? ctx.lineTo(x(s.t[i]), y(d)) : ctx.moveTo(x(s.t[i]), y(d))));
    ctx.stroke();
  }
  ctx.setLineDash([]);
  state.distanceLines = lines.length;
  const md = run.min_distance_m === null ? "" : `closest ${run.min_distance_m.toFixed(2)} m, `;
  $("run-summary").textContent =
    `run on ${run.backend}: ${md}${run.alerts.length} alert(s), arrival ${run.makespan_s.toFixed(1)} s`;
}

async function simulateRun() {
  if (!state.plan) return;
  status("simulating…");
  try {
    const body = { plan: state.plan, site: site(), store_events: Boolean(token()) };
    state.run = await api("POST", "/runs", body, true);
    drawDistance();
    if (token()) await loadDissonance();
    status("run done");
  } catch (err) { status("error: " + err.message); }
}

async function loadPending() {
  const items = await api("GET", "/sites/pending" + (site() ? "?site=" + encodeURIComponent(site()) : ""));
  const list = $("pending");
  list.replaceChildren();
  for (const p of items) {
    const li = document.createElement("li");
    li.textContent = `${p.robot_id || "robot"} at ${p.started_at || "?"}: “${p.text}”`;
    const b = document.createElement("button");
    b.textContent = "explain";
    b.onclick = () => { $("rationale").value = p.text; state.pendingIri = p.iri; };
    li.appendChild(b);
    list.appendChild(li);
  }
  if (!items.length) list.innerHTML = "<li>none</li>";
}

async function loadDissonance() {
  const q = `PREFIX intero: <https://w3id.org/intero/ns#> PREFIX prov: <http://www.w3.org/ns/prov#>
    SELECT ?run (MAX(?peak) AS ?p) WHERE { ?e a intero:DissonanceEvent ; prov:wasGeneratedBy ?run ;
    intero:peakDissonance ?peak } GROUP BY ?run ORDER BY ?run LIMIT 20`;
  const r = await fetch("/sparql?query=" + encodeURIComponent(q),
                        { headers: { Accept: "application/sparql-results+json" } });
  const rows = (await r.json()).results.bindings;
  const canvas = $("dissonance"), ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const w = canvas.width / Math.max(1, rows.length);
  const top = Math.max(1e-9, ...rows.map((b) => parseFloat(b.p.value)));
  rows.forEach((b, i) => {
    const h = (parseFloat(b.p.value) / top) * (canvas.height - 20);
    ctx.fillStyle = "#8e44ad";
    ctx.fillRect(i * w + 2, canvas.height - h, w - 4, h);
  });
  state.dissonanceRuns = rows.length;
}

async function refresh() {
  status("loading…");
  try {
    await loadLayers();
    await plan();
    await loadPending();
    await loadDissonance();
    status("ready");
  } catch (err) { status("error: " + err.message); }
}

async function preview(ev) {
  ev.preventDefault();
  try {
    const body = { records: [record()], dry_run: true };
    state.previewed = (await api("POST", "/rationale", body)).results[0];
    const list = $("facts");
    list.replaceChildren();
    for (const f of state.previewed.facts) {
      const li = document.createElement("li");
      li.textContent = [f.category, f.predicate && f.predicate.split(/[#/]/).pop(),
                        f.object ? f.object.split(/[#/]/).pop() : f.value, f.unit]
        .filter((x) => x !== null && x !== undefined && x !== "").join(" · ");
      list.appendChild(li);
    }
    if (!state.previewed.facts.length) list.innerHTML = `<li>no facts (${state.previewed.reason || "nothing recognised"})</li>`;
    $("facts-box").hidden = false;
    status("check the facts, then confirm");
  } catch (err) { status("error: " + err.message); }
}

async function confirmFacts() {
  try {
    const stored = (await api("POST", "/rationale", { records: [record()] }, true)).results[0];
    $("facts-box").hidden = true;
    $("rationale").value = "";
    status(`stored ${stored.facts.length} fact(s); re-planning…`);
    await loadLayers();
    await plan();
    await loadPending();
    status("plan updated");
  } catch (err) { status("error: " + err.message); }
}

$("load").onclick = refresh;
$("simulate").onclick = simulateRun;
$("plan-form").onsubmit = (ev) => { ev.preventDefault(); plan().catch((e) => status("error: " + e.message)); };
$("rationale-form").onsubmit = preview;
$("confirm").onclick = confirmFacts;
$("discard").onclick = () => { $("facts-box").hidden = true; };
const params = new URLSearchParams(location.search);
if (params.get("site")) { $("site").value = params.get("site"); refresh(); }
$("token").value = sessionStorage.getItem("intero-token") || "";
$("token").onchange = () => sessionStorage.setItem("intero-token", token());
