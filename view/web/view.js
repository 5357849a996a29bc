// The live view's page: polls the JSON API of `cbtrl view` / `cbtrl launch --serve`
// and draws the tree, the curves, the feasibility map and the processes in SVG.
// Plain JS with no library, so the page works with no network.
"use strict";

const SVG = "http://www.w3.org/2000/svg";
const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
const KIND_SYMBOL = {
  Sequence: "→", ReactiveSequence: "R→", Fallback: "?", ReactiveFallback: "R?", Inverter: "¬",
  ForceSuccess: "✓", ForceFailure: "✗", AlwaysSuccess: "S", AlwaysFailure: "F", SubTree: "⧉",
};
const state = { run: null, tree: null, processes: null, feasibilityVersion: null, feasibility: null, selected: null };

function el(tag, attrs = {}, parent = null, text = null) {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== null) e.textContent = text;
  if (parent) parent.appendChild(e);
  return e;
}
function html(tag, attrs = {}, parent = null, text = null) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== null) e.textContent = text;
  if (parent) parent.appendChild(e);
  return e;
}
function clear(e) { while (e.firstChild) e.removeChild(e.firstChild); }
async function getJson(path) {
  const r = await fetch(path, { cache: "no-store" });
  const j = await r.json();
  if (!r.ok) throw new Error(j.error || r.statusText);
  return j;
}
function fmt(v, digits = 3) {
  if (v === null || v === undefined) return "–";
  if (typeof v !== "number") return String(v);
  if (Math.abs(v) >= 1e6) return (v / 1e6).toFixed(2) + "M";
  if (Math.abs(v) >= 1e4) return (v / 1e3).toFixed(1) + "k";
  if (Number.isInteger(v) || Math.abs(v) >= 100) return String(Math.round(v));
  return v.toPrecision(digits);
}

// ---- the run ----------------------------------------------------------------
function drawRun(run) {
  const s = document.getElementById("run-summary");
  if (!run.config) { s.textContent = run.directory + ": waiting for the run to write config.yaml"; return; }
  s.textContent = `${run.method} on ${run.env} (${run.algorithm}, seed ${run.seed}), ${run.stages.length} stages — ${run.directory}`;
  const ev = document.getElementById("eval-section");
  if (run.eval) {
    ev.hidden = false;
    const t = document.getElementById("eval");
    clear(t);
    const e = run.eval;
    const conditions = Object.keys(e.violations || {});
    const head = html("tr", {}, t);
    for (const h of ["method", "episodes", "success", "timeout", "failure", "steps to complete", ...conditions.map((c) => c + " viol.")]) {
      html("th", {}, head, h);
    }
    const row = html("tr", {}, t);
    const pct = (x) => (x === undefined ? "–" : (100 * x).toFixed(1) + "%");
    const steps = e.steps_to_complete && e.steps_to_complete.mean !== undefined ? fmt(e.steps_to_complete.mean) : "–";
    const viol = conditions.map((c) => `${e.violations[c].count} (${fmt(e.violations[c].episodes_pct)}%)`);
    html("td", {}, row, e.method + (e.with_pc ? " (masked)" : ""));
    for (const v of [e.episodes, pct(e.success_rate), pct(e.timeout_rate), pct(e.failure_rate), steps, ...viol]) {
      html("td", { class: "num" }, row, String(v));
    }
  }
}

// ---- the tree -----------------------------------------------------------------
function layoutTree(nodes) {
  const pos = new Map();
  let leaf = 0;
  const place = (i, depth) => {
    const n = nodes[i];
    if (n.children.length === 0) { pos.set(i, { x: leaf++, depth }); return; }
    n.children.forEach((c) => place(c, depth + 1));
    const xs = n.children.map((c) => pos.get(c).x);
    pos.set(i, { x: (Math.min(...xs) + Math.max(...xs)) / 2, depth });
  };
  place(0, 0);
  return { pos, leaves: Math.max(leaf, 1), depth: Math.max(...[...pos.values()].map((p) => p.depth)) + 1 };
}

function drawTree(tree, live) {
  const svg = document.getElementById("tree");
  clear(svg);
  const { pos, leaves, depth } = layoutTree(tree.nodes);
  const cellW = 150, cellH = 84, w = leaves * cellW, h = depth * cellH + 20;
  svg.setAttribute("viewBox", `0 0 ${w} ${h}`);
  svg.style.height = Math.min(520, Math.max(220, h)) + "px";
  const at = (i) => ({ x: pos.get(i).x * cellW + cellW / 2, y: pos.get(i).depth * cellH + 30 });
  for (const [i, n] of tree.nodes.entries()) {
    for (const c of n.children) {
      const a = at(i), b = at(c);
      el("path", { class: "bt-edge", d: `M${a.x},${a.y + 16} C${a.x},${a.y + 45} ${b.x},${b.y - 45} ${b.x},${b.y - 16}` }, svg);
    }
  }
  // Per action node: which actors' slots are on it, and its steps in the last interval.
  const slots = new Map(), recent = new Map();
  let interval = 0;
  if (live) {
    interval = live.interval_seconds || 0;
    for (const p of live.processes || []) {
      (p.active_nodes || []).forEach((node) => {
        if (node <= 0) return;
        const m = slots.get(node) || new Map();
        m.set(p.name, (m.get(p.name) || 0) + 1);
        slots.set(node, m);
      });
      (p.node_steps_interval || []).forEach((n, node) => recent.set(node, (recent.get(node) || 0) + n));
    }
  }
  for (const [i, n] of tree.nodes.entries()) {
    const { x, y } = at(i);
    const isAction = n.progression_index !== undefined;
    const kind = n.kind === "Condition" ? "condition" : isAction ? "action" : "control";
    const g = el("g", { class: `bt-node ${kind}`, "data-name": n.name, "data-kind": n.kind }, svg);
    if (isAction) g.setAttribute("data-progression-index", n.progression_index);
    if (isAction && slots.has(n.progression_index)) g.classList.add("active");
    const label = n.name.length > 19 ? n.name.slice(0, 18) + "…" : n.name;
    if (kind === "condition") {
      el("ellipse", { cx: x, cy: y, rx: 66, ry: 16 }, g);
      el("text", { x, y }, g, label);
    } else if (kind === "action") {
      el("rect", { x: x - 68, y: y - 17, width: 136, height: 34, rx: 4 }, g);
      el("text", { x, y: y - 5 }, g, `${n.progression_index}. ${label}`);
      el("text", { x, y: y + 9, class: "tick" }, g, `π: ${n.controller}`);
      const steps = recent.get(n.progression_index);
      if (steps !== undefined) {
        el("text", { x, y: y + 29, class: "activity" }, g, interval > 0 ? `${fmt(steps / interval)} steps/s` : `${fmt(steps)} steps`);
      }
      let k = 0;
      for (const [actor, count] of slots.get(n.progression_index) || []) {
        const bx = x + 58 - 22 * k, by = y - 22;
        el("circle", { class: "actor-badge", cx: bx, cy: by, r: 9 }, g).appendChild(el("title", {}, null, `${actor}: ${count} slots`));
        el("text", { class: "actor-badge-text", x: bx, y: by }, g, String(count));
        k++;
      }
    } else {
      el("rect", { x: x - 40, y: y - 16, width: 80, height: 32, rx: 3 }, g);
      el("text", { x, y: y - 3, class: "symbol" }, g, KIND_SYMBOL[n.kind] || n.kind);
      if (n.name !== n.kind) el("text", { x, y: y + 11, class: "tick" }, g, label);
    }
    el("title", {}, g, `${n.kind} ${n.name}` + (isAction ? `\nΩ${n.progression_index}: ${n.operating_region}\nC${n.progression_index}: ${n.convergence_set}` : ""));
  }
  drawRegions(tree, recent, interval);
}

function drawRegions(tree, recent, interval) {
  const t = document.getElementById("regions");
  clear(t);
  const head = html("tr", {}, t);
  for (const h of ["i", "action node", "controller", "operating region Ωᵢ", "convergence set Cᵢ", "steps, last interval"]) html("th", {}, head, h);
  const actions = tree.nodes.filter((n) => n.progression_index !== undefined).sort((a, b) => a.progression_index - b.progression_index);
  for (const n of actions) {
    const r = html("tr", { "data-node": n.name }, t);
    html("td", { class: "num" }, r, String(n.progression_index));
    html("td", {}, r, n.name);
    html("td", {}, r, n.controller);
    html("code", {}, html("td", {}, r), n.operating_region);
    html("code", {}, html("td", {}, r), n.convergence_set);
    const steps = recent.get(n.progression_index);
    html("td", { class: "num" }, r, steps === undefined ? "–" : fmt(steps) + (interval > 0 ? ` in ${interval.toFixed(1)} s` : ""));
  }
  const g = html("tr", {}, t);
  html("td", {}, g, "0");
  html("td", { colspan: 2 }, g, "goal region S₀");
  html("code", {}, html("td", { colspan: 3 }, g), tree.goal_region);
}

// ---- learning curves ----------------------------------------------------------------
function lineChart(svg, title, series, yLabel, yRange = null) {
  clear(svg);
  const W = 620, H = 190, L = 56, R = 150, T = 20, B = 28;
  svg.setAttribute("viewBox", `0 0 ${W} ${H}`);
  el("text", { class: "title", x: L, y: 13 }, svg, title);
  const pts = series.flatMap((s) => s.points);
  if (pts.length === 0) { el("text", { class: "tick", x: L, y: H / 2 }, svg, "no points yet"); return; }
  const x0 = 0, x1 = Math.max(1, ...pts.map((p) => p[0]));
  let y0 = yRange ? yRange[0] : Math.min(...pts.map((p) => p[1]));
  let y1 = yRange ? yRange[1] : Math.max(...pts.map((p) => p[1]));
  if (y1 - y0 < 1e-9) { y0 -= 1; y1 += 1; }
  const px = (x) => L + ((x - x0) / (x1 - x0)) * (W - L - R), py = (y) => H - B - ((y - y0) / (y1 - y0)) * (H - T - B);
  el("line", { class: "axis", x1: L, y1: H - B, x2: W - R, y2: H - B }, svg);
  el("line", { class: "axis", x1: L, y1: T, x2: L, y2: H - B }, svg);
  for (let k = 0; k <= 4; k++) {
    const yv = y0 + ((y1 - y0) * k) / 4, xv = x0 + ((x1 - x0) * k) / 4;
    el("text", { class: "tick", x: L - 4, y: py(yv), "text-anchor": "end", "dominant-baseline": "middle" }, svg, fmt(yv));
    el("text", { class: "tick", x: px(xv), y: H - B + 12, "text-anchor": "middle" }, svg, fmt(xv));
  }
  el("text", { class: "tick", x: 10, y: T - 6 }, svg, yLabel);
  series.forEach((s, k) => {
    if (s.points.length === 0) return;
    const d = s.points.map((p, i) => `${i ? "L" : "M"}${px(p[0]).toFixed(1)},${py(p[1]).toFixed(1)}`).join("");
    el("path", { class: "curve", d, stroke: s.color, "data-series": s.name, "data-points": s.points.length }, svg);
    if (s.points.length === 1) el("circle", { cx: px(s.points[0][0]), cy: py(s.points[0][1]), r: 2.5, fill: s.color }, svg);
    el("rect", { x: W - R + 10, y: T + k * 16, width: 10, height: 10, fill: s.color }, svg);
    el("text", { class: "legend", x: W - R + 24, y: T + k * 16 + 9 }, svg, s.name);
  });
}

function drawMetrics(m, run) {
  const col = Object.fromEntries((m.columns || []).map((c, i) => [c, i]));
  const stages = run && run.stages ? run.stages : [];
  const byStage = new Map();
  for (const row of m.rows || []) {
    const s = row[col.stage];
    if (!byStage.has(s)) byStage.set(s, []);
    byStage.get(s).push(row);
  }
  const name = (s, rows) => (stages[s] ? stages[s].name : rows[0][col.controller]);
  const constraint = (s) => {
    const nodes = stages[s] ? stages[s].constrained_nodes : [];
    return nodes.length ? nodes.map((n) => "C" + n).join(", ") : "no constraint";
  };
  const pick = (rows, key, scale = 1) =>
    rows.filter((r) => r[col[key]] !== null && r[col[key]] !== undefined).map((r) => [r[col.controller_steps], scale * r[col[key]]]);
  const ret = [], success = [], viol = [];
  [...byStage.entries()].forEach(([s, rows], k) => {
    const color = PALETTE[k % PALETTE.length];
    ret.push({ name: name(s, rows), color, points: pick(rows, "episode_return") });
    success.push({ name: name(s, rows) + " (training)", color, points: pick(rows, "success_rate", 100) });
    const ev = pick(rows, "eval_success_rate", 100);
    if (ev.length) success.push({ name: name(s, rows) + " (evaluation)", color: PALETTE[(k + 4) % PALETTE.length], points: ev });
    viol.push({ name: `${name(s, rows)}: ${constraint(s)}`, color, points: pick(rows, "violations") });
  });
  lineChart(document.getElementById("chart-return"), "training episode return", ret, "return");
  lineChart(document.getElementById("chart-success"), "success (training episodes, and the task at evaluation)", success, "%", [0, 100]);
  lineChart(document.getElementById("chart-violations"), "progress-constraint violations (leaving Cᵢ), cumulative", viol, "count");
  const note = document.getElementById("violations-by-node");
  note.textContent = m.violations_by_node
    ? "violations.csv, by the node that left its convergence set: " +
      Object.entries(m.violations_by_node).map(([n, c]) => `${n} ${c}`).join(", ")
    : "";
}

// ---- feasibility (goal-reach-2d) ----------------------------------------------------------------
function divergingColor(v) {  // red < 0 < blue, as plots/feasibility_node*.png
  const t = Math.max(-1, Math.min(1, v));
  const a = Math.abs(t);
  const c = t < 0 ? [202, 0, 32] : [5, 113, 176];
  return c.map((x) => Math.round(255 + (x - 255) * a));
}

function drawFeasibility(f) {
  const canvas = document.getElementById("feasibility-map");
  const ctx = canvas.getContext("2d");
  const img = ctx.createImageData(f.columns, f.rows);
  for (let r = 0; r < f.rows; r++) {
    for (let c = 0; c < f.columns; c++) {
      const [R, G, B] = divergingColor(f.values[r * f.columns + c]);
      const k = ((f.rows - 1 - r) * f.columns + c) * 4;  // row 0 is y = 0, drawn at the bottom
      img.data[k] = R; img.data[k + 1] = G; img.data[k + 2] = B; img.data[k + 3] = 255;
    }
  }
  const off = document.createElement("canvas");
  off.width = f.columns; off.height = f.rows;
  off.getContext("2d").putImageData(img, 0, 0);
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(off, 0, 0, canvas.width, canvas.height);
  const o = document.getElementById("feasibility-overlay");
  clear(o);
  const sx = 600 / (f.x[1] - f.x[0]), sy = 300 / (f.y[1] - f.y[0]);
  const X = (x) => (x - f.x[0]) * sx, Y = (y) => 300 - (y - f.y[0]) * sy;
  f.regions.forEach((r, k) => {
    el("rect", { class: "region", x: X(r.x[0]), y: Y(r.y[1]), width: (r.x[1] - r.x[0]) * sx, height: (r.y[1] - r.y[0]) * sy,
                 stroke: k === 0 ? "#ca0020" : "#c88c00" }, o);
    el("text", { class: "tick", x: X(r.x[0]) + 4, y: Y(r.y[1]) + 12 }, o, r.name);
  });
  el("circle", { class: "region", cx: X(f.goal.x), cy: Y(f.goal.y), r: f.goal.radius * sx, stroke: "#008c3c" }, o);
  if (state.selected) el("circle", { cx: X(state.selected[0]), cy: Y(state.selected[1]), r: 4, fill: "#282828" }, o);
  document.getElementById("feasibility-note").textContent =
    `estimator of node ${f.node}, version ${f.version} (${f.checkpoint}); V from ${fmt(f.min)} to ${fmt(f.max)}; mask threshold ${f.threshold}`;
}

async function drawMask() {
  if (!state.selected || !state.feasibility) return;
  const node = document.getElementById("feasibility-node").value;
  const vx = document.getElementById("mask-vx").value || 0, vy = document.getElementById("mask-vy").value || 0;
  const [x, y] = state.selected;
  const g = document.getElementById("mask-grid");
  try {
    const m = await getJson(`/api/mask?node=${node}&x=${x.toFixed(3)}&y=${y.toFixed(3)}&vx=${vx}&vy=${vy}`);
    clear(g);
    document.getElementById("mask-title").textContent =
      `mask at x=${x.toFixed(2)}, y=${y.toFixed(2)}, v=(${vx}, ${vy}): ${m.allowed} of 25 accelerations allowed` + (m.fallback ? " (fallback: none reached the threshold)" : "");
    const cell = 50;
    for (const a of m.actions) {
      const cx = (a.ax + 2) * cell + 6, cy = (2 - a.ay) * cell + 6;
      el("rect", { class: `mask-cell ${a.allowed ? "allowed" : "forbidden"}`, x: cx, y: cy, width: cell - 4, height: cell - 4, "data-action": a.action }, g);
      el("text", { class: "mask-cell-text", x: cx + cell / 2 - 2, y: cy + cell / 2 - 2 }, g, a.q.toFixed(2));
    }
  } catch (e) {
    document.getElementById("mask-title").textContent = e.message;
  }
  drawFeasibility(state.feasibility);
}

function setupFeasibility(run) {
  const nodes = [...new Set(run.stages.flatMap((s) => s.constrained_nodes))];
  const section = document.getElementById("feasibility-section");
  if (run.env !== "goal_reach_2d" || nodes.length === 0) { section.hidden = true; return false; }
  section.hidden = false;
  const select = document.getElementById("feasibility-node");
  if (select.options.length !== nodes.length) {
    clear(select);
    for (const n of nodes) html("option", { value: n }, select, `${n} (C${n})`);
  }
  return true;
}

async function refreshFeasibility() {
  const node = document.getElementById("feasibility-node").value;
  try {
    const f = await getJson(`/api/feasibility?node=${node}&columns=120&rows=60`);
    const changed = !state.feasibility || f.version !== state.feasibility.version || f.checkpoint !== state.feasibility.checkpoint;
    state.feasibility = f;
    if (!state.selected) state.selected = [14, 2.6];  // below U, as in the PNG
    drawFeasibility(f);
    if (changed) drawMask();
  } catch (e) {
    document.getElementById("feasibility-note").textContent = e.message;
  }
}

// ---- processes ----------------------------------------------------------------
function drawProcesses(live) {
  const t = document.getElementById("processes");
  clear(t);
  const cols = [
    ["name", "process"], ["running", "state"], ["stage", "stage"], ["steps_per_second", "steps/s"], ["env_steps", "steps"],
    ["policy_version", "policy v"], ["estimator_version", "estimator v"], ["policy_lag", "policy lag"],
    ["estimator_lag", "estimator lag"], ["queue_depth", "queue"], ["episodes", "episodes"], ["violations", "violations"],
    ["mask_fallbacks", "mask fallbacks"],
  ];
  const head = html("tr", {}, t);
  for (const [, h] of cols) html("th", {}, head, h);
  for (const p of live.processes || []) {
    const r = html("tr", { "data-process": p.name }, t);
    for (const [k] of cols) {
      if (k === "running") {
        const ended = p.exit_code === undefined ? (p.finished ? "finished" : "stopped") : p.exit_code === 0 ? "finished" : `exit ${p.exit_code}`;
        html("td", { class: p.running ? "running" : "stopped" }, r, p.running ? "running" : ended);
      } else {
        html("td", { class: k === "name" ? "" : "num" }, r, k === "name" ? p.name : fmt(p[k]));
      }
    }
  }
  document.getElementById("processes-note").textContent =
    live.note || `learner queue: batches received and not yet learned; trainer queue: estimator updates owed. Updated ${fmt(live.seconds)} s into the launch.`;
}

// ---- polling ----------------------------------------------------------------
async function tick(what, fn, period) {
  try { await fn(); document.getElementById("status").textContent = "updated " + new Date().toLocaleTimeString(); }
  catch (e) { document.getElementById("status").textContent = `${what}: ${e.message}`; }
  setTimeout(() => tick(what, fn, period), period);
}

async function refreshRun() {
  const run = await getJson("/api/run");
  state.run = run;
  drawRun(run);
  if (!run.config) return;
  if (!state.tree) state.tree = await getJson("/api/tree");
  drawTree(state.tree, state.processes);
  if (setupFeasibility(run) && !state.feasibilityStarted) {
    state.feasibilityStarted = true;
    tick("feasibility", refreshFeasibility, 3000);
  }
}

document.getElementById("feasibility-overlay").addEventListener("click", (ev) => {
  const f = state.feasibility;
  if (!f) return;
  const box = ev.currentTarget.getBoundingClientRect();
  state.selected = [f.x[0] + ((ev.clientX - box.left) / box.width) * (f.x[1] - f.x[0]),
                    f.y[1] - ((ev.clientY - box.top) / box.height) * (f.y[1] - f.y[0])];
  drawMask();
});
for (const id of ["mask-vx", "mask-vy"]) document.getElementById(id).addEventListener("change", drawMask);
document.getElementById("feasibility-node").addEventListener("change", () => { state.feasibility = null; refreshFeasibility(); });

tick("run", refreshRun, 4000);
tick("metrics", async () => drawMetrics(await getJson("/api/metrics"), state.run), 2000);
tick("processes", async () => {
  state.processes = await getJson("/api/processes");
  drawProcesses(state.processes);
  if (state.tree) drawTree(state.tree, state.processes);
}, 1000);
