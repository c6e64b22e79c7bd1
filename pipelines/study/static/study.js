// The study's page: one form per kind of feedback, the robot's plan and the belief, redrawn
// from the server's state after every answer. The server checks every answer; this page only
// helps a person give one (it highlights the cells a drawn path can take next, say).
"use strict";

const SVG = "http://www.w3.org/2000/svg";
const PARTICIPANT = decodeURIComponent(location.pathname.split("/").filter(Boolean).pop());
const TAB_KEY = `rrc-study-tab-${PARTICIPANT}`;
const TOKEN_KEY = `rrc-study-token-${PARTICIPANT}`;
// The link's token (?token=...): kept for this tab, then taken out of the address bar, so that
// the address shown, bookmarked or sent on carries no token.
const linked = new URLSearchParams(location.search).get("token");
if (linked) {
  sessionStorage.setItem(TOKEN_KEY, linked);
  history.replaceState(null, "", location.pathname);
}
const TITLES = {
  comparison: "Which path do you prefer?", demonstration: "Show the robot your path",
  correction: "Correct the robot's path", off: "Stop the robot, or let it go on?",
  language: "Tell the robot what to do", reward_punishment: "Reward or punish the robot",
  credit_assignment: "Which stretch of the robot's path was best?",
  proxy_reward: "Which behaviour is closest to what you want?",
};
const COLOURS = ["#1a56db", "#c27803", "#7e3af2", "#057a55", "#e02424", "#0694a2"];

// --- worlds drawn by their own script (pipelines/study/static/worlds/<type>.js) -------------
// A world whose state carries `world: {type, ...}` is drawn by the script that registered that
// type: RRC.registerWorld(type, {render(container, query, answerApi), describe(query)}).
// answerApi: {answer(body), state, element, svgElement}; the server checks every answer.
window.RRC = window.RRC || { worlds: {} };
window.RRC.registerWorld = (type, world) => {
  window.RRC.worlds[type] = world;
  if (study.state && study.state.world && study.state.world.type === type) render(study.state);
};
function customWorld(state) { return state.world ? window.RRC.worlds[state.world.type] : null; }

const study = {
  state: null, tab: sessionStorage.getItem(TAB_KEY), token: sessionStorage.getItem(TOKEN_KEY),
  busy: false,
};
window.rrcStudy = study;  // the page's state, for people (and tests) who want to look inside

function element(tag, attributes = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (key === "onclick") node.addEventListener("click", value);
    else if (value !== null && value !== undefined && value !== false) node.setAttribute(key, value);
  }
  for (const child of children) node.append(child);
  return node;
}

function svgElement(tag, attributes = {}) {
  const node = document.createElementNS(SVG, tag);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  return node;
}

// --- talking to the server ------------------------------------------------------------------

async function request(method, path, body) {
  const response = await fetch(`/api/sessions/${encodeURIComponent(PARTICIPANT)}/${path}`, {
    method, headers: { "Content-Type": "application/json", Authorization: `Bearer ${study.token || ""}` },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const data = await response.json().catch(() => ({ error: `HTTP ${response.status}` }));
  if (!response.ok) throw Object.assign(new Error(data.error || "refused"), { status: response.status });
  return data;
}

function showMessage(text, takeOver = false) {
  const box = document.getElementById("message");
  box.replaceChildren(text);
  if (takeOver) box.append(element("button", { type: "button", onclick: () => open(true) }, "Take over here"));
  box.hidden = false;
}

function clearMessage() { document.getElementById("message").hidden = true; }

async function open(takeOver = false) {
  if (!study.token) {
    showMessage("token: missing; allowed: the link you were given (it ends with ?token=...)");
    document.getElementById("progress").textContent = "Not answering here";
    return;
  }
  try {
    const opened = await request("POST", "open", { tab: study.tab, take_over: takeOver });
    study.tab = opened.tab;
    sessionStorage.setItem(TAB_KEY, opened.tab);
    clearMessage();
    render(opened.state);
  } catch (error) {
    showMessage(error.message, error.status === 409 && error.message.startsWith("tab:"));
    document.getElementById("progress").textContent = "Not answering here";
  }
}

async function send(path, body) {
  if (study.busy) return;
  study.busy = true;
  try {
    const state = await request("POST", path, { tab: study.tab, query_id: study.state.query.id, ...body });
    clearMessage();
    document.getElementById("last").textContent = state.last ? `Recorded: ${state.last}. The robot's plan and belief are updated.` : "";
    render(state);
  } catch (error) {
    showMessage(error.message, error.status === 409 && error.message.startsWith("tab:"));
  } finally {
    study.busy = false;
  }
}

const answer = (body) => send("answer", body);

// --- drawing a grid -------------------------------------------------------------------------

function cellSize(grid, width) { return Math.max(12, Math.min(44, Math.floor(width / grid.cols))); }

function centre(grid, cell, size) {
  return [(cell % grid.cols + 0.5) * size, (Math.floor(cell / grid.cols) + 0.5) * size];
}

function drawPath(svg, grid, walk, size, style) {
  if (!walk || walk.length === 0) return;
  const points = walk.map((cell) => centre(grid, cell, size).join(",")).join(" ");
  svg.append(svgElement("polyline", {
    class: "path", points, stroke: style.colour, "stroke-width": style.width || size / 4,
    "stroke-dasharray": style.dash || "none", opacity: style.opacity || 0.9,
  }));
  if (walk.length === 1) {
    const [x, y] = centre(grid, walk[0], size);
    svg.append(svgElement("circle", { cx: x, cy: y, r: size / 5, fill: style.colour }));
  }
}

// A grid with its start (S) and goal (G), the given paths, and optionally clickable cells.
function drawGrid(grid, { width = 420, paths = [], onCell = null, label = "" } = {}) {
  const size = cellSize(grid, width);
  const svg = svgElement("svg", {
    width: grid.cols * size, height: grid.rows * size, role: "img",
    "aria-label": label || `${grid.rows} by ${grid.cols} grid, ${grid.name}`,
  });
  for (let cell = 0; cell < grid.rows * grid.cols; cell += 1) {
    const rect = svgElement("rect", {
      class: "cell", x: (cell % grid.cols) * size, y: Math.floor(cell / grid.cols) * size,
      width: size, height: size, fill: grid.colours[cell], "data-cell": cell,
    });
    if (onCell) rect.addEventListener("click", () => onCell(cell));
    svg.append(rect);
  }
  for (const path of paths) drawPath(svg, grid, path.walk, size, path);
  for (const [cell, text] of [[grid.start, "S"], [grid.goal, "G"]]) {
    const [x, y] = centre(grid, cell, size);
    const mark = svgElement("text", { class: "mark", x, y: y + 4, "text-anchor": "middle" });
    mark.textContent = text;
    svg.append(mark);
  }
  svg.cellSize = size;
  return svg;
}

// --- the forms ------------------------------------------------------------------------------

function choicePanels(query, grid, width, buttonText) {
  const panels = element("div", { class: "choices" });
  query.choices.forEach((choice, index) => {
    const name = query.kind === "comparison" ? `path ${"AB"[index] || index + 1}` : choice.label;
    panels.append(element("div", { class: "choice" },
      element("h3", {}, name),
      drawGrid(grid, { width, paths: [{ walk: choice.walk, colour: COLOURS[index % COLOURS.length] }],
                       label: `${name}, drawn on the grid` }),
      buttonFor(query, index, buttonText(name))));
  });
  return panels;
}

function buttonFor(query, index, text, extra = {}) {
  return element("button", {
    type: "button", class: "primary", ...extra,
    onclick: study.state.answered_by === "person" ? () => answer({ choice: index }) : null,
    disabled: study.state.answered_by !== "person",
  }, text);
}

function comparisonForm(query, grid) {
  return choicePanels(query, grid, 300, (name) => `I prefer ${name}`);
}

function proxyForm(query, grid) {
  return choicePanels(query, grid, 200, (name) => `Choose ${name}`);
}

function robotPicture(query, grid, extraPaths = [], width = 420) {
  return drawGrid(grid, { width, paths: [{ walk: query.robot, colour: "#111", opacity: 0.55 }, ...extraPaths],
                          label: "The robot's path on the grid" });
}

function pickForm(query, grid, { legend, highlight }) {
  const fieldset = element("fieldset", {}, element("legend", {}, legend));
  const picture = element("div", {}, robotPicture(query, grid));
  query.choices.forEach((choice, index) => {
    const input = element("input", { type: "radio", name: "pick", value: index, id: `pick-${index}` });
    const show = () => picture.replaceChildren(robotPicture(query, grid,
      highlight ? [{ walk: choice.walk, colour: "#f59e0b", width: 10 }] : []));
    input.addEventListener("focus", show);
    input.addEventListener("change", show);
    const swatch = choice.colour ? element("span", { class: "swatch", style: `background:${choice.colour}`,
                                                     role: "img", "aria-label": `colour ${choice.colour}` }) : "";
    fieldset.append(element("label", { for: `pick-${index}` }, input, swatch, choice.label));
  });
  const submit = element("button", {
    type: "button", class: "primary", disabled: study.state.answered_by !== "person",
    onclick: () => {
      const picked = fieldset.querySelector("input:checked");
      if (!picked) showMessage("choice: none picked yet; allowed: pick one of the options first");
      else answer({ choice: Number(picked.value) });
    },
  }, "Submit");
  return element("div", { class: "choices" }, picture, element("div", {}, fieldset, submit));
}

function rewardForm(query, grid) {
  return element("div", {}, robotPicture(query, grid), element("div", {},
    buttonFor(query, 0, "+1 Reward the robot"), buttonFor(query, 1, "−1 Punish the robot")));
}

function offForm(query, grid) {
  const stopCell = query.robot[query.stop_step];
  const holder = element("div", { class: "drawing" });
  let step = 0;
  const frame = () => {
    const svg = robotPicture(query, grid);
    const size = svg.cellSize;
    const [sx, sy] = centre(grid, stopCell, size);
    svg.append(svgElement("rect", { x: sx - size / 2 + 2, y: sy - size / 2 + 2, width: size - 4,
                                    height: size - 4, fill: "none", stroke: "#c81e1e", "stroke-width": 3 }));
    const [x, y] = centre(grid, query.robot[step], size);
    svg.append(svgElement("circle", { cx: x, cy: y, r: size / 3, fill: "#111", stroke: "#fff", "stroke-width": 2 }));
    holder.replaceChildren(svg);
  };
  frame();
  // the robot plays its path up to the marked cell, where it would be switched off, and waits
  const timer = setInterval(() => {
    if (!holder.isConnected || step >= query.stop_step) { clearInterval(timer); return; }
    step += 1;
    frame();
  }, 350);
  const stop = buttonFor(query, 0, "Stop the robot (S)", { class: "stop", "aria-keyshortcuts": "S" });
  const go = buttonFor(query, 1, "Let it continue (C)", { class: "", "aria-keyshortcuts": "C" });
  const form = element("div", {}, holder, element("p", { class: "note" },
    "The red square marks where the robot stops if you switch it off."), stop, go);
  form.addEventListener("keydown", (event) => {
    if (event.key === "s" || event.key === "S") stop.click();
    if (event.key === "c" || event.key === "C") go.click();
  });
  return form;
}

// Drawing a path: the person extends it cell by cell (click or arrow keys); only cells that
// continue one of the query's paths are taken, and clicking a cell of the path cuts it there.
function drawForm(query, grid) {
  const walks = query.choices.map((choice) => choice.walk);
  let path = query.kind === "correction" ? [...query.robot] : [grid.start];
  const holder = element("div", {
    class: "drawing", tabindex: 0, role: "application",
    "aria-label": "Path drawing grid: arrow keys extend the path, Backspace takes back a step, Enter submits",
  });
  const status = element("p", { "aria-live": "polite", class: "note" });
  const submit = element("button", { type: "button", class: "primary", onclick: () => submitPath() }, "Submit path");
  const prefix = (walk) => walk.length >= path.length && path.every((cell, i) => walk[i] === cell);
  const nextCells = () => new Set(walks.filter((walk) => prefix(walk) && walk.length > path.length)
    .map((walk) => walk[path.length]));
  const complete = () => walks.some((walk) => walk.length === path.length && prefix(walk));
  const extend = (cell) => {
    if (nextCells().has(cell)) path.push(cell);
    else if (path.includes(cell)) path = path.slice(0, path.indexOf(cell) + 1);
    else { status.textContent = "That cell continues none of the paths on offer: take a highlighted cell."; return; }
    redraw();
  };
  const redraw = () => {
    const paths = query.kind === "correction" ? [{ walk: query.robot, colour: "#111", opacity: 0.35, dash: "4 4" }] : [];
    paths.push({ walk: path, colour: "#1a56db" });
    const svg = drawGrid(grid, { width: 460, paths, onCell: study.state.answered_by === "person" ? extend : null,
                                 label: "The grid to draw your path on" });
    for (const cell of nextCells()) svg.querySelector(`rect[data-cell="${cell}"]`).classList.add("allowed");
    holder.replaceChildren(svg);
    submit.disabled = !complete() || study.state.answered_by !== "person";
    status.textContent = complete() ? "Your path is complete: submit it, or keep changing it."
      : `Your path has ${path.length - 1} moves; the highlighted cells continue it.`;
  };
  const submitPath = () => { if (complete()) answer({ cells: path }); };
  holder.addEventListener("keydown", (event) => {
    const last = path[path.length - 1];
    const moves = { ArrowUp: -grid.cols, ArrowDown: grid.cols, ArrowLeft: -1, ArrowRight: 1 };
    if (event.key in moves) {
      const column = last % grid.cols;
      if ((event.key === "ArrowLeft" && column === 0) || (event.key === "ArrowRight" && column === grid.cols - 1)) return;
      extend(last + moves[event.key]);
    } else if (event.key === "Backspace" && path.length > 1) {
      path.pop();
      redraw();
    } else if (event.key === "Enter") submitPath();
    else return;
    event.preventDefault();
  });
  const undo = element("button", { type: "button", onclick: () => { if (path.length > 1) { path.pop(); redraw(); } } }, "Undo a step");
  const restart = element("button", { type: "button", onclick: () => {
    path = query.kind === "correction" ? [...query.robot] : [grid.start]; redraw(); } }, "Start over");
  redraw();
  return element("div", {}, holder, status, submit, undo, restart);
}

function formFor(query, grid) {
  switch (query.kind) {
    case "comparison": return comparisonForm(query, grid);
    case "proxy_reward": return proxyForm(query, grid);
    case "demonstration": case "correction": return drawForm(query, grid);
    case "off": return offForm(query, grid);
    case "reward_punishment": return rewardForm(query, grid);
    case "language": return pickForm(query, grid, { legend: "What should the robot do?", highlight: false });
    default: return pickForm(query, grid, { legend: "The best stretch of the robot's path", highlight: true });
  }
}

function simulateControls() {
  const once = element("button", { type: "button", class: "primary", onclick: () => send("simulate", {}) },
    "Let the simulated human answer");
  const all = element("button", { type: "button", onclick: async () => {
    while (study.state.query && !study.state.done) {
      await send("simulate", {});
      if (!document.getElementById("message").hidden) break;
    }
  } }, "Answer every query");
  return element("p", {}, "A simulated human answers in this study. ", once, all);
}

// --- the belief and the learning curve ------------------------------------------------------

function beliefPlot(posterior) {
  const width = 330, height = 170, pad = 26;
  const svg = svgElement("svg", { width, height, role: "img", "aria-label": "The posterior over rewards" });
  const three = posterior.features === 3;
  const yRange = three ? [-90, 90] : [0, Math.max(...posterior.points.map((p) => p[1]), 1e-9)];
  const sx = (x) => pad + ((x + 180) / 360) * (width - pad - 6);
  const sy = (y) => height - pad - ((y - yRange[0]) / (yRange[1] - yRange[0])) * (height - pad - 8);
  svg.append(svgElement("line", { class: "axis", x1: pad, y1: height - pad, x2: width - 6, y2: height - pad }));
  svg.append(svgElement("line", { class: "axis", x1: pad, y1: 8, x2: pad, y2: height - pad }));
  const top = Math.max(...posterior.points.map((p) => p[2]));
  if (three) {
    for (const [x, y, w] of posterior.points) {
      if (w < top * 1e-3) continue;
      svg.append(svgElement("circle", { cx: sx(x), cy: sy(y), r: 1.5 + 6 * Math.sqrt(w / top),
                                        fill: "#1a56db", opacity: 0.25 + 0.6 * (w / top) }));
    }
  } else {
    const sorted = [...posterior.points].sort((a, b) => a[0] - b[0]);
    svg.append(svgElement("polyline", { class: "path", stroke: "#1a56db", "stroke-width": 2,
      points: sorted.map(([x, y]) => `${sx(x)},${sy(y)}`).join(" ") }));
  }
  const marker = (point, colour, text) => {
    if (!point) return;
    const y = three ? sy(point[1]) : height - pad - 6;
    svg.append(svgElement("circle", { cx: sx(point[0]), cy: y, r: 5, fill: "none", stroke: colour, "stroke-width": 2.5 }));
    const label = svgElement("text", { class: "label", x: sx(point[0]) + 7, y: y - 6 });
    label.textContent = text;
    svg.append(label);
  };
  marker(posterior.mean, "#111", "mean");
  marker(posterior.true, "#c81e1e", "true");
  const xLabel = svgElement("text", { class: "label", x: pad, y: height - 8 });
  xLabel.textContent = three ? "reward direction: azimuth (red → green), −180° … 180°"
    : "reward angle (goal, lava), −180° … 180°";
  svg.append(xLabel);
  const yLabel = svgElement("text", { class: "label", x: 2, y: 14 });
  yLabel.textContent = three ? "elev." : "prob.";
  svg.append(yLabel);
  return svg;
}

function curvePlot(curve) {
  const width = 330, height = 110, pad = 26;
  const svg = svgElement("svg", { width, height, role: "img", "aria-label": "Entropy and regret after each answer" });
  const series = [["entropy", "#1a56db"], ["regret", "#c81e1e"]];
  const xs = (i) => pad + (i / Math.max(1, curve.length - 1)) * (width - pad - 6);
  series.forEach(([name, colour], row) => {
    const values = curve.map((point) => point[name]).filter((value) => value !== null && Number.isFinite(value));
    if (values.length === 0) return;
    const top = Math.max(...values, 1e-9);
    const ys = (v) => height - pad - (v / top) * (height - pad - 8);
    svg.append(svgElement("polyline", { class: "path", stroke: colour, "stroke-width": 2,
      points: curve.map((point, i) => `${xs(i)},${ys(point[name])}`).join(" ") }));
    const label = svgElement("text", { class: "label", x: width - 150, y: 14 + 13 * row, fill: colour });
    label.textContent = `${name}: ${values[values.length - 1].toFixed(3)}`;
    svg.append(label);
  });
  svg.append(svgElement("line", { class: "axis", x1: pad, y1: height - pad, x2: width - 6, y2: height - pad }));
  const xLabel = svgElement("text", { class: "label", x: pad, y: height - 8 });
  xLabel.textContent = `answers 0 … ${curve.length - 1}`;
  svg.append(xLabel);
  return svg;
}

// --- the page -------------------------------------------------------------------------------

function render(state) {
  study.state = state;
  const query = state.query;
  document.getElementById("progress").textContent = state.done
    ? `All ${state.n_queries} queries answered — thank you, ${state.participant}!`
    : `Participant ${state.participant} · query ${query.number} of ${state.n_queries}`;
  document.getElementById("kind-title").textContent = state.done ? "The session is complete" : TITLES[query.kind];
  document.getElementById("kind-sentence").textContent = state.done
    ? "Your answers are saved. The robot's final plan and belief are on the right." : query.sentence;
  const form = document.getElementById("form");
  form.replaceChildren();
  const world = customWorld(state);
  if (!state.done) {
    form.setAttribute("data-kind", query.kind);
    if (state.answered_by !== "person") form.append(simulateControls());
    if (world) world.render(form, query, { answer, state, element, svgElement });
    else form.append(formFor(query, state.grid));
  } else {
    form.removeAttribute("data-kind");
  }
  if (world) {
    document.getElementById("plan").replaceChildren(world.describe(query, state));
    if (world.belief) document.getElementById("belief").replaceChildren(world.belief(state, { element, svgElement }));
  } else {
    document.getElementById("plan").replaceChildren(drawGrid(state.grid, {
      width: 320, paths: [{ walk: state.plan, colour: "#111" }], label: "The robot's plan on the grid" }));
    document.getElementById("belief").replaceChildren(beliefPlot(state.posterior));
  }
  document.getElementById("plan-world").textContent = `World: ${state.grid.name}.`;
  document.getElementById("belief-note").textContent = world ? "" : state.posterior.features === 3
    ? "Each dot is a reward on the sphere of colour weights; bigger and darker: more probable."
    : "The probability of each reward on the circle of (goal, lava) weights.";
  document.getElementById("curve").replaceChildren(curvePlot(state.curve));
  const list = document.getElementById("kind-list");
  list.replaceChildren();
  for (const kind of state.kinds) {
    const classes = [kind.offered ? "offered" : "", query && query.kind === kind.kind ? "current" : ""].join(" ");
    list.append(element("dt", { class: classes.trim() || null }, kind.kind.replace("_", " ")),
                element("dd", {}, kind.sentence));
  }
}

open();
