// The experimenter's dashboard: the participants' progress, flags, learned rewards and learning
// curves, redrawn every few seconds from GET /api/experimenter/overview; links made through
// POST /api/links; the study exported as one archive. Drawn with SVG, no library.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";
const TOKEN_KEY = "rrc-study-experimenter-token";
const linkedToken = new URLSearchParams(location.search).get("token");
if (linkedToken) {  // kept for this tab, then out of the address bar (as a participant's page)
  sessionStorage.setItem(TOKEN_KEY, linkedToken);
  history.replaceState(null, "", location.pathname);
}
const dashboard = { token: sessionStorage.getItem(TOKEN_KEY), overview: null, links: {} };
window.rrcDashboard = dashboard;  // for people (and tests) who want to look inside
const REFRESH_MS = 1500;

function node(tag, attributes = {}, ...children) {
  const made = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (value !== null && value !== undefined && value !== false) made.setAttribute(key, value);
  }
  for (const child of children) made.append(child);
  return made;
}

function svgNode(tag, attributes = {}, text = null) {
  const made = document.createElementNS(SVG_NS, tag);
  for (const [key, value] of Object.entries(attributes)) made.setAttribute(key, value);
  if (text !== null) made.textContent = text;
  return made;
}

function showMessage(text) {
  const box = document.getElementById("message");
  box.textContent = text;
  box.hidden = !text;
}

async function call(method, path, body) {
  const response = await fetch(path, {
    method, headers: { "Content-Type": "application/json", Authorization: `Bearer ${dashboard.token || ""}` },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  if (!response.ok) {
    const data = await response.json().catch(() => ({ error: `HTTP ${response.status}` }));
    throw new Error(data.error || `HTTP ${response.status}`);
  }
  return response;
}

// --- drawing --------------------------------------------------------------------------------

// Lines of [x, y] points (y may be null: left out) on one plot; `series` is [{points, colour, name}].
function linePlot(series, { width = 220, height = 70, label = "", yName = "" } = {}) {
  const pad = 18;
  const svg = svgNode("svg", { width, height, viewBox: `0 0 ${width} ${height}`, role: "img", "aria-label": label });
  const all = series.flatMap((s) => s.points.filter((p) => p[1] !== null));
  if (all.length === 0) {
    svg.append(svgNode("text", { x: pad, y: height / 2 }, "no answer yet"));
    return svg;
  }
  const xMax = Math.max(1, ...all.map((p) => p[0]));
  const yMax = Math.max(1e-9, ...all.map((p) => p[1]));
  const sx = (x) => pad + (x / xMax) * (width - pad - 4);
  const sy = (y) => height - pad + 4 - (y / yMax) * (height - pad - 4);
  svg.append(svgNode("line", { class: "axis", x1: pad, y1: height - pad + 4, x2: width - 4, y2: height - pad + 4 }));
  svg.append(svgNode("line", { class: "axis", x1: pad, y1: 4, x2: pad, y2: height - pad + 4 }));
  for (const s of series) {
    const points = s.points.filter((p) => p[1] !== null);
    svg.append(svgNode("polyline", { fill: "none", stroke: s.colour, "stroke-width": 2, "stroke-dasharray": s.dash || "",
      points: points.map(([x, y]) => `${sx(x)},${sy(y)}`).join(" ") }));
  }
  svg.append(svgNode("text", { x: pad, y: height - 2 }, `answers 0…${xMax}`));
  svg.append(svgNode("text", { x: width - 4, y: 12, "text-anchor": "end" }, `${yName} max ${yMax.toFixed(2)}`));
  return svg;
}

// The learned reward (posterior mean) as bars around 0, one per feature.
function rewardBars(weights, names) {
  const width = Math.max(120, 18 * weights.length), height = 64, mid = 30;
  const svg = svgNode("svg", { width, height, role: "img",
    "aria-label": `learned reward: ${weights.map((w, i) => `${names[i] || i} ${w.toFixed(2)}`).join(", ")}` });
  const top = Math.max(1e-9, ...weights.map(Math.abs));
  const step = width / weights.length;
  svg.append(svgNode("line", { class: "axis", x1: 0, y1: mid, x2: width, y2: mid }));
  weights.forEach((w, i) => {
    const h = (Math.abs(w) / top) * (mid - 4);
    svg.append(svgNode("rect", { x: i * step + 2, width: step - 4, y: w >= 0 ? mid - h : mid, height: Math.max(h, 0.5),
      fill: w >= 0 ? "#1a56db" : "#b00020" }));
    svg.append(svgNode("text", { x: i * step + step / 2, y: height - 2, "text-anchor": "middle" }, String(names[i] || i).slice(0, 3)));
  });
  return svg;
}

function curveOf(row, measure) { return row.curve.map((p) => [p.answered, p[measure]]); }

function status(row) {
  if (!row.started) return ["not started", ""];
  const flags = [];
  if (row.failed_attention) flags.push("failed an attention check");
  if (row.completed) flags.unshift("complete");
  else flags.unshift(row.done ? "incomplete (questions answered, at the questionnaire)" : "incomplete");
  // the records that are not answers learned from, and the places filled without an answer
  const names = { attention: "attention checks", practice: "practice", undone: "undone", skip: "skipped", cant_tell: "can't tell" };
  const others = Object.entries(names).filter(([key]) => (row.statuses || {})[key])
    .map(([key, name]) => `${name} ${row.statuses[key]}`);
  if (others.length) flags.push(others.join(", "));
  return [flags.join("; "), row.failed_attention ? "failed" : row.completed ? "done" : "incomplete"];
}

function render(overview) {
  dashboard.overview = overview;
  const { study, counts } = overview;
  document.getElementById("summary").textContent =
    `${counts.linked} linked · ${counts.started} started · ${counts.done} with every question answered · ` +
    `${counts.incomplete} incomplete · ${counts.failed_attention} failed attention · ` +
    `${study.n_queries} queries each · kinds ${study.kinds.join(", ")} · study ${study.config_hash}`;
  const body = document.querySelector("#participants tbody");
  body.replaceChildren();
  for (const row of overview.participants) {
    const [text, kind] = status(row);
    const kinds = Object.entries(row.kinds).map(([k, n]) => `${k.replace("_", " ")} ${n}`).join(", ") || "—";
    const series = [{ points: curveOf(row, "entropy"), colour: "#1a56db" }];
    if (study.known_reward) series.push({ points: curveOf(row, "regret"), colour: "#b00020", dash: "4 2" });
    body.append(node("tr", { class: kind || null, "data-participant": row.participant },
      node("th", { scope: "row" }, row.participant),
      node("td", {}, `${row.answered} of ${row.n_queries}`,
           node("progress", { max: row.n_queries, value: row.answered, "aria-label": `${row.participant}: ${row.answered} of ${row.n_queries} answered` })),
      node("td", {}, text),
      node("td", {}, kinds),
      node("td", {}, row.learned_reward ? rewardBars(row.learned_reward, study.features) : "—"),
      node("td", {}, row.started ? linePlot(series, { label: `${row.participant}'s learning curve`, yName: "entropy" }) : "—"),
      node("td", {}, row.last_answer ? row.last_answer.replace("T", " ").slice(0, 19) : "—")));
  }
  const across = overview.across;
  const series = [{ points: across.map((p) => [p.answered, p.entropy]), colour: "#1a56db", name: "entropy" }];
  if (study.known_reward) series.push({ points: across.map((p) => [p.answered, p.regret]), colour: "#b00020", dash: "4 2", name: "regret" });
  for (const row of overview.participants.filter((r) => r.started)) {
    series.unshift({ points: curveOf(row, study.known_reward ? "regret" : "entropy"), colour: "#b9c3d6" });
  }
  document.getElementById("across").replaceChildren(linePlot(series, { width: 520, height: 200,
    label: "learning curves across participants", yName: study.known_reward ? "regret / entropy" : "entropy" }));
  document.getElementById("across-note").textContent = study.known_reward
    ? "Grey: each participant's regret; blue: the mean entropy; red dashed: the mean regret (a true reward is known)."
    : "Grey: each participant's entropy; blue: their mean (no true reward is known, so no regret).";
}

async function refresh() {
  try {
    const response = await call("GET", "/api/experimenter/overview");
    render(await response.json());
    showMessage("");
  } catch (error) {
    showMessage(error.message);
  }
}

document.getElementById("links-form").addEventListener("submit", async (event) => {
  event.preventDefault();
  const names = document.getElementById("links-names").value.split(",").map((s) => s.trim()).filter(Boolean);
  const n = names.length ? 0 : Number(document.getElementById("links-n").value);
  try {
    const made = await (await call("POST", "/api/links", { n, participants: names })).json();
    const list = document.getElementById("links");
    for (const [participant, path] of Object.entries(made.links)) {
      dashboard.links[participant] = `${location.origin}${path}`;
      list.append(node("li", { "data-participant": participant }, `${participant} ${location.origin}${path}`));
    }
    showMessage("");
    refresh();
  } catch (error) {
    showMessage(error.message);
  }
});

document.getElementById("export").addEventListener("click", async () => {
  const note = document.getElementById("export-status");
  try {
    const response = await call("GET", "/api/experimenter/export");
    const name = (response.headers.get("Content-Disposition") || "").match(/filename="([^"]+)"/);
    const url = URL.createObjectURL(await response.blob());
    const anchor = node("a", { href: url, download: name ? name[1] : "study.zip" });
    document.body.append(anchor);
    anchor.click();
    anchor.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
    note.textContent = `Exported ${name ? name[1] : "study.zip"}.`;
  } catch (error) {
    showMessage(error.message);
  }
});

if (!dashboard.token) showMessage("token: missing; allowed: the experimenter's link, /experimenter?token=<the token the server printed>");
else { refresh(); setInterval(refresh, REFRESH_MS); }
