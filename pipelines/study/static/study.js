// The study's page: the participant's path (instructions, consent, a practice question, the
// questions, a questionnaire, the debrief), one form per kind of feedback, redrawn from the
// server's state after every step. The server checks every answer; this page only helps a
// person give one. A world is drawn by the script that registers it (RRC.registerWorld); the
// server lists those scripts (GET /api/study: world_scripts).
"use strict";

const PARTICIPANT = decodeURIComponent(location.pathname.split("/").filter(Boolean).pop());
const TAB_KEY = `rrc-study-tab-${PARTICIPANT}`;
const TOKEN_KEY = `rrc-study-token-${PARTICIPANT}`;
const READ_KEY = `rrc-study-read-${PARTICIPANT}`;
// The link's token (?token=...): kept for this tab, then taken out of the address bar, so that
// the address shown, bookmarked or sent on carries no token.
const linked = new URLSearchParams(location.search).get("token");
if (linked) {
  sessionStorage.setItem(TOKEN_KEY, linked);
  history.replaceState(null, "", location.pathname);
}
const SVG = "http://www.w3.org/2000/svg";
const TITLES = {
  comparison: "Which path do you prefer?", demonstration: "Show the robot your path",
  correction: "Correct the robot's path", off: "Stop the robot, or let it go on?",
  language: "Tell the robot what to do", reward_punishment: "Reward or punish the robot",
  credit_assignment: "Which stretch of the robot's path was best?",
  proxy_reward: "Which behaviour is closest to what you want?",
  ranking: "Put the paths in order", rating: "How good is the robot's path?",
  binary: "Is the robot's path a good one?", weak_comparison: "Which path do you prefer?",
  scale: "Which path is better, and by how much?",
  set_valued: "Is the robot's path the best one?",
};
const LETTERS = "ABCDEFGHIJ";

const study = {
  state: null, tab: sessionStorage.getItem(TAB_KEY), token: sessionStorage.getItem(TOKEN_KEY),
  busy: false, info: null, worlds: {}, page: null,
};
window.rrcStudy = study;  // the page's state, for people (and tests) who want to look inside

// --- helpers a world's script uses too --------------------------------------------------------

function element(tag, attributes = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (key === "onclick") node.addEventListener("click", value);
    else if (value !== null && value !== undefined && value !== false) node.setAttribute(key, value);
  }
  for (const child of children) if (child !== null && child !== undefined) node.append(child);
  return node;
}

function svgElement(tag, attributes = {}) {
  const node = document.createElementNS(SVG, tag);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  return node;
}

function canAnswer() { return study.state && study.state.answered_by === "person" && !study.busy; }

// A button that sends one answer (a choice index, or any request body).
function answerButton(text, body, extra = {}) {
  return element("button", {
    type: "button", class: "primary", ...extra, disabled: study.state.answered_by !== "person",
    onclick: () => answer(typeof body === "number" ? { choice: body } : body),
  }, text);
}

// A labelled group of options (radio buttons) and a submit button: a rating, a scale, a
// language choice, a stretch of a path. ``options`` are {label, value, extra (a node)}.
function optionGroup(legend, options, { submitText = "Submit my answer", onPick = null, name = "pick" } = {}) {
  const fieldset = element("fieldset", { class: "options" }, element("legend", {}, legend));
  options.forEach((option, index) => {
    const id = `${name}-${index}`;
    const input = element("input", { type: "radio", name, value: option.value, id });
    if (onPick) {
      input.addEventListener("change", () => onPick(index));
      input.addEventListener("focus", () => onPick(index));
    }
    fieldset.append(element("label", { for: id, class: "option" }, input, option.extra || null,
                            element("span", {}, option.label)));
  });
  const submit = element("button", {
    type: "button", class: "primary", disabled: study.state.answered_by !== "person",
    onclick: () => {
      const picked = fieldset.querySelector("input:checked");
      if (!picked) showMessage("Please pick one of the options first.");
      else answer({ choice: Number(picked.value) });
    },
  }, submitText);
  return element("div", { class: "option-form" }, fieldset, submit);
}

// Put items in order with buttons (keyboard and pointer alike): ``items`` are nodes, one per
// choice; the answer is the order of the choices, best first.
function rankingForm(query, picture) {
  let order = query.choices.map((_, index) => index);
  const list = element("ol", { class: "ranking", "aria-label": "Your order, best first" });
  const status = element("p", { class: "note", "aria-live": "polite" });
  const ordinal = (place) => ["first", "second", "third", "fourth", "fifth", "sixth"][place] || `number ${place + 1}`;
  const move = (place, by, focusName) => {
    const target = place + by;
    if (target < 0 || target >= order.length) return;
    [order[place], order[target]] = [order[target], order[place]];
    draw();
    status.textContent = `${focusName} is now ${ordinal(target)}.`;
    const again = list.querySelector(`button[data-choice="${order[target]}"][data-by="${by}"]`)
      || list.querySelector(`button[data-choice="${order[target]}"]:not([disabled])`);
    if (again) again.focus();
  };
  const draw = () => {
    list.replaceChildren();
    order.forEach((choice, place) => {
      const name = `path ${LETTERS[choice]}`;
      const up = element("button", { type: "button", "data-choice": choice, "data-by": -1,
        "aria-label": `Move ${name} up`, disabled: place === 0,
        onclick: () => move(place, -1, name) }, "↑ Up");
      const down = element("button", { type: "button", "data-choice": choice, "data-by": 1,
        "aria-label": `Move ${name} down`, disabled: place === order.length - 1,
        onclick: () => move(place, 1, name) }, "↓ Down");
      list.append(element("li", { class: "rank-item" },
        element("div", { class: "rank-head" }, element("strong", {}, `${place + 1}. ${name}`), up, down),
        picture(choice, name)));
    });
  };
  draw();
  const submit = element("button", { type: "button", class: "primary",
    disabled: study.state.answered_by !== "person", onclick: () => answer({ order: [...order] }) },
    "Submit this order");
  return element("div", {}, element("p", {}, "The best first: move a path up or down with its buttons."),
                 list, status, submit);
}

// What a world's script gets: RRC.registerWorld(type, {render(container, query, answerApi),
// describe(query)}) and optionally legend(state) (shown with the instructions and under each
// question), plan(state) (the robot's plan, when the study shows the internals) and
// belief(state, {element, svgElement}) (the belief drawn its own way, likewise). render
// appends the question's form to ``container``; ``answerApi`` is {state, answer(body),
// element, canAnswer()}: ``answer`` sends {choice}, {cells}, {order} or {text} (words, in a
// world that reads them) for the query asked. title(query) (the page's heading) is optional
// too. Skip, "can't tell" and undo are the page's.
const RRC = {
  worlds: study.worlds, element, svgElement, answerButton, optionGroup, rankingForm, LETTERS,
  registerWorld(type, world) {
    if (typeof world.render !== "function" || typeof world.describe !== "function") {
      throw new Error(`registerWorld: ${type}: allowed: {render(container, query, answerApi), describe(query)}`);
    }
    study.worlds[type] = world;
  },
};
window.RRC = RRC;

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
  box.replaceChildren(element("p", {}, text));
  if (takeOver) box.append(element("button", { type: "button", onclick: () => open(true) }, "Take over here"));
  box.hidden = false;
}

function clearMessage() { document.getElementById("message").hidden = true; }

function announce(text) {
  const live = document.getElementById("announce");
  live.textContent = "";
  setTimeout(() => { live.textContent = text; }, 30);
}

async function loadWorlds() {
  const info = await fetch("/api/study").then((response) => response.json());
  study.info = info;
  for (const src of info.world_scripts || []) {
    await new Promise((resolve, reject) => {
      const script = element("script", { src });
      script.addEventListener("load", resolve);
      script.addEventListener("error", () => reject(new Error(`world script ${src}: not loaded`)));
      document.head.append(script);
    });
  }
}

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

async function send(path, body, confirm = true) {
  if (study.busy) return;
  study.busy = true;
  try {
    const state = await request("POST", path, { tab: study.tab, ...body });
    clearMessage();
    const wasPractice = study.state && study.state.phase === "practice";
    render(state, confirm ? confirmation(state, path, wasPractice) : "");
  } catch (error) {
    showMessage(error.message, error.status === 409 && error.message.startsWith("tab:"));
  } finally {
    study.busy = false;
  }
}

function confirmation(state, path, wasPractice) {
  if (path === "undo") return "Your last answer was taken back. Please answer this question again.";
  if (wasPractice) return "That was the practice question. The real questions start now.";
  return state.last ? `${state.last} Your answer is saved.` : "";
}

const answer = (body) => send("answer", { query_id: study.state.query.id, ...body });

// --- the pages ------------------------------------------------------------------------------

function heading(text) {
  return element("h2", { id: "page-title", tabindex: "-1" }, text);
}

function paragraphs(text) {
  return (text || "").split(/\n\s*\n/).map((part) => element("p", {}, part));
}

function instructionsPage(state) {
  const next = element("button", { type: "button", class: "primary", onclick: () => {
    sessionStorage.setItem(READ_KEY, "1");
    render(study.state);
  } }, "Next");
  return [heading("What this study is about"), ...paragraphs(state.pages.task), legendFor(state), next]
    .filter(Boolean);
}

function legendFor(state) {
  const world = study.worlds[state.world.type];
  return world && world.legend ? world.legend(state) : null;
}

function consentPage(state) {
  const box = element("input", { type: "checkbox", id: "agree" });
  const go = element("button", { type: "button", class: "primary", onclick: () => {
    if (!box.checked) showMessage("Please tick the box to say you agree, or close the page to stop.");
    else send("consent", { agree: true }, false);
  } }, "Continue");
  return [heading("Taking part"), ...paragraphs(state.pages.consent),
          element("p", { class: "agree" }, box, element("label", { for: "agree" },
            " I have read this and I agree to take part.")), go];
}

function questionnairePage(state) {
  const form = element("form", { class: "questionnaire", "aria-labelledby": "page-title" });
  state.pages.questionnaire.forEach((question, number) => {
    const id = `question-${question.id}`;
    if (question.options.length) {
      const fieldset = element("fieldset", { class: "options" }, element("legend", {}, question.text));
      question.options.forEach((option, index) => {
        const inputId = `${id}-${index}`;
        fieldset.append(element("label", { for: inputId, class: "option" },
          element("input", { type: "radio", name: question.id, value: option, id: inputId }),
          element("span", {}, option)));
      });
      form.append(fieldset);
    } else {
      form.append(element("p", {}, element("label", { for: id }, question.text)),
                  element("textarea", { id, name: question.id, rows: 3 }));
    }
  });
  const submit = element("button", { type: "button", class: "primary", onclick: () => {
    const answers = {};
    for (const question of state.pages.questionnaire) {
      const picked = form.querySelector(`[name="${question.id}"]:checked`);
      const text = form.querySelector(`textarea[name="${question.id}"]`);
      answers[question.id] = picked ? picked.value : text ? text.value : "";
    }
    send("questionnaire", { answers }, false);
  } }, "Send my answers");
  return [heading("A few last questions"), form, submit];
}

function debriefPage(state) {
  const parts = [heading("Thank you"), ...paragraphs(state.debrief)];
  if (state.completion_code) {
    parts.push(element("p", {}, "Your completion code: ",
                       element("strong", { class: "code" }, state.completion_code)),
               element("p", { class: "note" }, "Copy this code to where the study asks for it."));
  }
  return parts;
}

function queryPage(state) {
  const query = state.query;
  const world = study.worlds[state.world.type];
  const title = world && world.title ? world.title(query, state)
    : query.attention ? "Which path do you prefer?" : TITLES[query.kind] || "Your answer";
  const parts = [heading(title)];
  if (query.practice) parts.push(element("p", { class: "practice" }, "Practice question: this one is not used to teach the robot."));
  if (query.instruction) parts.push(element("p", { class: "instruction" }, query.instruction));
  else parts.push(element("p", { class: "sentence" }, plainSentence(query)));
  const form = element("div", { id: "form", "data-kind": query.kind });
  if (state.answered_by !== "person") form.append(simulateControls());
  if (!world) form.append(element("p", {}, `This page cannot draw a ${state.world.type} world.`));
  else world.render(form, query, { state, answer, element, canAnswer });
  parts.push(form);
  if (state.answered_by === "person") parts.push(stepControls(state));
  parts.push(legendFor(state));
  return parts.filter(Boolean);
}

function plainSentence(query) {
  // the kind's sentence without its name ("Comparison: ..."): the task in plain words
  const sentence = query.sentence || "";
  const colon = sentence.indexOf(": ");
  return colon > 0 ? sentence.slice(colon + 2).replace(/^./, (c) => c.toUpperCase()) : sentence;
}

function stepControls(state) {
  const query = state.query;
  const tie = ["comparison", "proxy_reward", "ranking", "scale", "weak_comparison"].includes(query.kind);
  const controls = element("div", { class: "steps", role: "group", "aria-label": "Other answers" });
  if (!query.practice) {
    controls.append(element("button", { type: "button", onclick: () => send("skip", { query_id: query.id, reason: "skip" }) }, "Skip this question"));
    if (query.kind !== "weak_comparison") {
      controls.append(element("button", { type: "button", onclick: () => send("skip", { query_id: query.id, reason: "cant_tell" }) },
                              tie ? "I can't tell" : "I can't tell / no opinion"));
    }
  }
  controls.append(element("button", { type: "button", disabled: !state.can_undo,
                                      onclick: () => send("undo", {}) }, "Undo my last answer"));
  return controls;
}

function simulateControls() {
  const once = element("button", { type: "button", class: "primary", onclick: () => send("simulate", { query_id: study.state.query.id }) },
    "Let the simulated human answer");
  const all = element("button", { type: "button", onclick: async () => {
    while (study.state.query && !study.state.done) {
      await send("simulate", { query_id: study.state.query.id });
      if (!document.getElementById("message").hidden) break;
    }
  } }, "Answer every query");
  return element("p", {}, "A simulated human answers in this study. ", once, all);
}

function progressText(state) {
  const n = state.n_queries;
  switch (state.phase) {
    case "consent": return "Before you start";
    case "practice": return `Practice question · then ${n} questions`;
    case "queries": return `Question ${state.query.number} of ${n}`;
    case "questionnaire": return `All ${n} questions answered · a few last questions`;
    default: return `All ${n} questions answered · finished`;
  }
}

function currentPage(state) {
  const read = sessionStorage.getItem(READ_KEY) === "1";
  if (state.answered_by === "person" && !read && (state.phase === "consent" || state.phase === "practice"
      || (state.phase === "queries" && state.answered === 0))) return "instructions";
  return state.phase;
}

function render(state, confirmText = "") {
  const previous = study.state;
  study.state = state;
  const page = currentPage(state);
  const samePlace = previous && study.page === page && page === "queries" && previous.query
    && state.query && previous.query.id === state.query.id;
  study.page = page;
  document.getElementById("progress").textContent = progressText(state);
  const stage = document.getElementById("stage");
  stage.setAttribute("data-page", page);
  const builders = { instructions: instructionsPage, consent: consentPage, practice: queryPage,
                     queries: queryPage, questionnaire: questionnairePage, debrief: debriefPage };
  stage.replaceChildren(...builders[page](state));
  document.getElementById("last").textContent = confirmText;
  renderInternals(state);
  if (!samePlace) {
    const title = document.getElementById("page-title");
    if (title) title.focus();
    announce([confirmText, progressText(state), title ? title.textContent : ""].filter(Boolean).join(" "));
  }
}

// --- the learner's internals (only when the study shows them) ---------------------------------

function renderInternals(state) {
  const aside = document.getElementById("internals");
  aside.hidden = !state.internals || !state.posterior;
  if (aside.hidden) { aside.replaceChildren(); return; }
  const world = study.worlds[state.world.type];
  const plan = element("div", { id: "plan" });
  if (world && world.plan) plan.append(world.plan(state));
  aside.replaceChildren(
    element("h2", {}, "What the robot has learned"),
    element("section", { "aria-label": "The robot's plan now" }, element("h3", {}, "The robot's plan now"), plan,
            element("p", { class: "note" }, state.grid && state.grid.name ? `World: ${state.grid.name}.` : "")),
    element("section", { "aria-label": "The belief" }, element("h3", {}, "What the robot believes you like"),
            element("div", { id: "belief" }, world && world.belief
              ? world.belief(state, { element, svgElement }) : beliefPlot(state.posterior))),
    element("section", { "aria-label": "Learning so far" }, element("h3", {}, "Learning so far"),
            element("div", { id: "curve" }, curvePlot(state.curve))),
    kindList(state));
}

function kindList(state) {
  const list = element("dl", { id: "kind-list" });
  for (const kind of state.kinds) {
    list.append(element("dt", {}, kind.kind.replace(/_/g, " ") + (kind.offered ? "" : " (not asked)")),
                element("dd", {}, kind.sentence));
  }
  return element("section", { "aria-label": "The kinds of feedback" }, element("h3", {}, "The kinds of feedback"), list);
}

function beliefPlot(posterior) {
  const width = 330, height = 170, pad = 26;
  const svg = svgElement("svg", { width, height, role: "img", "aria-label": "The posterior over rewards" });
  const three = posterior.features === 3;
  const yRange = three ? [-90, 90] : [0, Math.max(...posterior.points.map((p) => p[1]), 1e-9)];
  const sx = (x) => pad + ((x + 180) / 360) * (width - pad - 6);
  const sy = (y) => height - pad - ((y - yRange[0]) / (yRange[1] - yRange[0])) * (height - pad - 8);
  svg.append(svgElement("line", { class: "axis", x1: pad, y1: height - pad, x2: width - 6, y2: height - pad }));
  const top = Math.max(...posterior.points.map((p) => p[2]));
  if (three) {
    for (const [x, y, w] of posterior.points) {
      if (w < top * 1e-3) continue;
      svg.append(svgElement("circle", { cx: sx(x), cy: sy(y), r: 1.5 + 6 * Math.sqrt(w / top),
                                        fill: "#1a56db", opacity: 0.25 + 0.6 * (w / top) }));
    }
  } else {
    const sorted = [...posterior.points].sort((a, b) => a[0] - b[0]);
    svg.append(svgElement("polyline", { class: "line", stroke: "#1a56db", "stroke-width": 2,
      points: sorted.map(([x, y]) => `${sx(x)},${sy(y)}`).join(" ") }));
  }
  const label = svgElement("text", { class: "label", x: pad, y: height - 8 });
  label.textContent = three ? "reward direction: azimuth, −180° … 180°" : "reward angle, −180° … 180°";
  svg.append(label);
  return svg;
}

function curvePlot(curve) {
  const width = 330, height = 110, pad = 26;
  const svg = svgElement("svg", { width, height, role: "img", "aria-label": "Entropy and regret after each answer" });
  [["entropy", "#1a56db"], ["regret", "#b91c1c"]].forEach(([name, colour], row) => {
    const values = curve.map((point) => point[name]).filter((value) => value !== null && Number.isFinite(value));
    if (values.length === 0) return;
    const top = Math.max(...values, 1e-9);
    const xs = (i) => pad + (i / Math.max(1, curve.length - 1)) * (width - pad - 6);
    const ys = (v) => height - pad - (v / top) * (height - pad - 8);
    svg.append(svgElement("polyline", { class: "line", stroke: colour, "stroke-width": 2,
      points: curve.map((point, i) => `${xs(i)},${ys(point[name])}`).join(" ") }));
    const label = svgElement("text", { class: "label", x: width - 150, y: 14 + 13 * row });
    label.textContent = `${name}: ${values[values.length - 1].toFixed(3)}`;
    svg.append(label);
  });
  return svg;
}

loadWorlds().then(() => open()).catch((error) => showMessage(error.message));
