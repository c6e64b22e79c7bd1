// The grid worlds (env=rgb_worlds and env=lava_paper) on the study's page: a grid of coloured
// cells, each with the letter of its colour, the start (S) and the goal (G); paths drawn black
// on a white casing (one of the two contrasts with any cell); a sentence for every path; and a
// form for every kind of feedback the grids ground. Registered as RRC.registerWorld("grid").
"use strict";

(function () {
  const { element, svgElement, answerButton, optionGroup, rankingForm, LETTERS } = window.RRC;

  function stageWidth() {
    const stage = document.getElementById("stage");
    return Math.max(200, (stage ? stage.clientWidth : 360) - 8);
  }

  function cellSize(grid, width) { return Math.max(14, Math.min(44, Math.floor(width / grid.cols))); }

  function centre(grid, cell, size) {
    return [(cell % grid.cols + 0.5) * size, (Math.floor(cell / grid.cols) + 0.5) * size];
  }

  function luminance(hex) {
    const channel = (i) => {
      const c = parseInt(hex.slice(i, i + 2), 16) / 255;
      return c <= 0.03928 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4;
    };
    return 0.2126 * channel(1) + 0.7152 * channel(3) + 0.0722 * channel(5);
  }

  function legendOf(grid, colour) { return (grid.legend && grid.legend[colour]) || { letter: "", name: "" }; }

  // "From S: right 3, down 2, right 1, to G. It goes through purple (A) 3 times, olive (B) 2."
  function describeWalk(grid, walk, { complete = true } = {}) {
    if (!walk || walk.length === 0) return "No path.";
    const names = { [-grid.cols]: "up", [grid.cols]: "down", [-1]: "left", [1]: "right" };
    const runs = [];
    for (let i = 1; i < walk.length; i += 1) {
      const name = names[walk[i] - walk[i - 1]] || "jump";
      if (runs.length && runs[runs.length - 1][0] === name) runs[runs.length - 1][1] += 1;
      else runs.push([name, 1]);
    }
    const counts = new Map();
    for (const cell of walk.slice(1)) {
      const { letter, name } = legendOf(grid, grid.colours[cell]);
      const key = letter ? `${name} (${letter})` : name;
      if (key) counts.set(key, (counts.get(key) || 0) + 1);
    }
    const moves = runs.length ? runs.map(([name, n]) => `${name} ${n}`).join(", ") : "no move yet";
    const end = walk[walk.length - 1] === grid.goal ? ", to G" : complete ? "" : ", so far";
    const through = [...counts].map(([key, n]) => `${key} ${n}`).join(", ");
    return `From S: ${moves}${end}.` + (through ? ` Cells entered: ${through}.` : "");
  }

  // A grid with its start (S) and goal (G), each cell's letter, the given paths, and optionally
  // clickable cells. ``paths``: {walk, kind: "main" | "under" | "highlight"}.
  function drawGrid(grid, { width = 420, paths = [], onCell = null, label = "", interactive = false } = {}) {
    const size = cellSize(grid, Math.min(width, stageWidth()));
    const svg = svgElement("svg", { width: grid.cols * size, height: grid.rows * size,
                                    viewBox: `0 0 ${grid.cols * size} ${grid.rows * size}` });
    if (!interactive) {
      svg.setAttribute("role", "img");
      svg.setAttribute("aria-label", label || "The grid");
    } else {
      svg.setAttribute("aria-hidden", "true");
    }
    for (let cell = 0; cell < grid.rows * grid.cols; cell += 1) {
      const x = (cell % grid.cols) * size, y = Math.floor(cell / grid.cols) * size;
      const rect = svgElement("rect", { class: "cell", x, y, width: size, height: size,
                                        fill: grid.colours[cell], "data-cell": cell });
      if (onCell) rect.addEventListener("click", () => onCell(cell));
      svg.append(rect);
      const { letter } = legendOf(grid, grid.colours[cell]);
      if (letter && cell !== grid.start && cell !== grid.goal) {
        const text = svgElement("text", { class: "letter", x: x + size * 0.22, y: y + size * 0.36,
          fill: luminance(grid.colours[cell]) > 0.18 ? "#000" : "#fff", "font-size": Math.max(8, size * 0.3) });
        text.textContent = letter;
        svg.append(text);
      }
    }
    for (const path of paths) drawPath(svg, grid, path, size);
    for (const [cell, text] of [[grid.start, "S"], [grid.goal, "G"]]) {
      const [x, y] = centre(grid, cell, size);
      svg.append(svgElement("circle", { class: "mark-bg", cx: x, cy: y, r: size * 0.34, fill: "#fff", stroke: "#000", "stroke-width": 2 }));
      const mark = svgElement("text", { class: "mark", x, y: y + size * 0.13, "text-anchor": "middle",
                                        "font-size": Math.max(9, size * 0.38) });
      mark.textContent = text;
      svg.append(mark);
    }
    svg.cellSize = size;
    return svg;
  }

  function drawPath(svg, grid, path, size) {
    const walk = path.walk;
    if (!walk || walk.length === 0) return;
    const points = walk.map((cell) => centre(grid, cell, size).join(",")).join(" ");
    const width = Math.max(3, size / 6);
    if (path.kind === "under") {  // the robot's path under a correction: dashed, behind
      svg.append(svgElement("polyline", { class: "path", points, stroke: "#fff", "stroke-width": width + 3, opacity: 0.9 }));
      svg.append(svgElement("polyline", { class: "path", points, stroke: "#000", "stroke-width": width,
                                          "stroke-dasharray": `${size / 4} ${size / 5}` }));
      return;
    }
    const core = path.kind === "highlight" ? "#000" : "#000";
    svg.append(svgElement("polyline", { class: "path", points, stroke: "#fff", "stroke-width": width + (path.kind === "highlight" ? 8 : 4) }));
    svg.append(svgElement("polyline", { class: "path", points, stroke: core, "stroke-width": path.kind === "highlight" ? width + 3 : width }));
    const [ex, ey] = centre(grid, walk[walk.length - 1], size);
    if (walk.length > 1) svg.append(svgElement("circle", { cx: ex, cy: ey, r: width, fill: "#000", stroke: "#fff", "stroke-width": 2 }));
  }

  function picture(grid, walk, name, { width = 300, kind = "main", extra = [] } = {}) {
    const text = describeWalk(grid, walk);
    return element("figure", { class: "picture" },
      drawGrid(grid, { width, paths: [...extra, { walk, kind }], label: `${name}: ${text}` }),
      element("figcaption", { class: "path-text" }, text));
  }

  function panels(query, grid, names, buttons, width = 300) {
    const holder = element("div", { class: "choices" });
    query.choices.forEach((choice, index) => {
      holder.append(element("section", { class: "choice", "aria-label": names[index] },
        element("h3", {}, names[index]), picture(grid, choice.walk, names[index], { width }),
        buttons ? buttons(index) : null));
    });
    return holder;
  }

  const pathName = (index) => `Path ${LETTERS[index]}`;

  function robotPicture(query, grid, extra = [], width = 420) {
    return picture(grid, query.robot, "The robot's path", { width, extra });
  }

  // --- the forms -------------------------------------------------------------------------------

  function comparisonForm(query, grid) {
    return panels(query, grid, query.choices.map((_, i) => pathName(i)),
                  (i) => answerButton(`I prefer path ${LETTERS[i]}`, i));
  }

  function proxyForm(query, grid) {
    const names = query.choices.map((choice) => choice.label.replace(/^./, (c) => c.toUpperCase()));
    return panels(query, grid, names, (i) => answerButton(`Choose ${query.choices[i].label}`, i), 220);
  }

  function weakForm(query, grid) {
    const names = [pathName(0), pathName(1)];
    return element("div", {}, panels(query, grid, names, null),
      element("div", { class: "answers", role: "group", "aria-label": "Your answer" },
        ...query.answers.map((text, i) => answerButton(text, i))));
  }

  function scaleForm(query, grid) {
    // from "A much better" to "B much better": the answers' indices run the other way
    const options = query.answers.map((label, value) => ({ label, value })).reverse();
    return element("div", {}, panels(query, grid, [pathName(0), pathName(1)], null),
      optionGroup("How much better is one path than the other?", options, { name: "scale" }));
  }

  function ratingForm(query, grid) {
    const options = query.answers.map((label, value) => ({ label, value }));
    return element("div", { class: "choices" }, robotPicture(query, grid),
      optionGroup("How good is the robot's path?", options, { name: "rating" }));
  }

  function binaryForm(query, grid) {
    return element("div", { class: "choices" }, robotPicture(query, grid),
      element("div", { class: "answers", role: "group", "aria-label": "Your answer" },
        answerButton(query.answers[1], 1), answerButton(query.answers[0], 0)));
  }

  function setValuedForm(query, grid) {
    return element("div", { class: "choices" }, robotPicture(query, grid),
      element("div", { class: "answers", role: "group", "aria-label": "Your answer" },
        answerButton(query.answers[0], 0), answerButton(query.answers[1], 1)));
  }

  function rewardForm(query, grid) {
    return element("div", { class: "choices" }, robotPicture(query, grid),
      element("div", { class: "answers", role: "group", "aria-label": "Your answer" },
        answerButton("Reward the robot", 0), answerButton("Punish the robot", 1)));
  }

  function languageForm(query, grid) {
    const options = query.choices.map((choice, value) => {
      const { letter, name } = legendOf(grid, choice.colour);
      return { label: `${choice.label}${letter ? ` (letter ${letter})` : ""}`, value,
               extra: element("span", { class: "swatch", style: `background:${choice.colour}`, "aria-hidden": "true" }, letter) };
    });
    return element("div", { class: "choices" }, robotPicture(query, grid),
      optionGroup("What should the robot do?", options, { name: "pick" }));
  }

  function creditForm(query, grid) {
    const holder = element("div", {}, robotPicture(query, grid));
    const show = (index) => holder.replaceChildren(robotPicture(query, grid,
      [{ walk: query.robot, kind: "under" }], 420));
    const options = query.choices.map((choice, value) => ({ label: `${choice.label}: ${describeWalk(grid, choice.walk, { complete: false })}`, value }));
    const group = optionGroup("The best stretch of the robot's path", options, { name: "pick", onPick: (index) => {
      holder.replaceChildren(picture(grid, query.choices[index].walk, `Moves ${index + 1}`, {
        width: 420, kind: "highlight", extra: [{ walk: query.robot, kind: "under" }] }));
    } });
    show(0);
    return element("div", { class: "choices" }, holder, group);
  }

  function offForm(query, grid) {
    const stopCell = query.robot[query.stop_step];
    const holder = element("div", { class: "drawing" });
    let step = 0;
    const frame = () => {
      const svg = drawGrid(grid, { width: 420, paths: [{ walk: query.robot, kind: "under" }],
        label: `The robot's path: ${describeWalk(grid, query.robot)} If you stop it, it stops after move ${query.stop_step}.` });
      const size = svg.cellSize;
      const [sx, sy] = centre(grid, stopCell, size);
      svg.append(svgElement("rect", { x: sx - size / 2 + 2, y: sy - size / 2 + 2, width: size - 4, height: size - 4,
                                      fill: "none", stroke: "#000", "stroke-width": 4 }));
      svg.append(svgElement("rect", { x: sx - size / 2 + 5, y: sy - size / 2 + 5, width: size - 10, height: size - 10,
                                      fill: "none", stroke: "#fff", "stroke-width": 2 }));
      const [x, y] = centre(grid, query.robot[step], size);
      svg.append(svgElement("circle", { cx: x, cy: y, r: size / 3, fill: "#000", stroke: "#fff", "stroke-width": 3 }));
      holder.replaceChildren(svg);
    };
    frame();
    const timer = setInterval(() => {
      if (!holder.isConnected || step >= query.stop_step) { clearInterval(timer); return; }
      step += 1;
      frame();
    }, 350);
    const stop = answerButton("Stop the robot (S)", 0, { class: "stop", "aria-keyshortcuts": "S" });
    const go = answerButton("Let it continue (C)", 1, { class: "", "aria-keyshortcuts": "C" });
    const form = element("div", {}, holder,
      element("p", { class: "path-text" }, `The robot's path: ${describeWalk(grid, query.robot)}`),
      element("p", { class: "note" }, `The square with a thick border marks where the robot stays if you stop it (after move ${query.stop_step}).`),
      stop, go);
    form.addEventListener("keydown", (event) => {
      if (event.key === "s" || event.key === "S") stop.click();
      if (event.key === "c" || event.key === "C") go.click();
    });
    return form;
  }

  // Drawing a path: any path from the start, one neighbouring cell at a time (click, or the
  // arrow keys), ending when it reaches the goal; clicking a cell of the path cuts it back there.
  // A correction starts from the robot's path and is sent only once changed.
  function drawForm(query, grid, api) {
    const correction = query.kind === "correction";
    const start = () => (correction ? [...query.robot] : [grid.start]);
    let path = start();
    const holder = element("div", {
      class: "drawing", tabindex: 0, role: "application",
      "aria-label": "Path drawing grid: the arrow keys extend your path, Backspace takes back a step, Enter sends it",
    });
    const status = element("p", { "aria-live": "polite", class: "note" });
    const text = element("p", { class: "path-text" });
    const submit = element("button", { type: "button", class: "primary", onclick: () => submitPath() }, "Submit path");
    const last = () => path[path.length - 1];
    const complete = () => last() === grid.goal;
    const changed = () => !correction || path.length !== query.robot.length || path.some((c, i) => c !== query.robot[i]);
    const neighbours = (cell) => {
      const out = [];
      const column = cell % grid.cols;
      if (cell - grid.cols >= 0) out.push(cell - grid.cols);
      if (cell + grid.cols < grid.rows * grid.cols) out.push(cell + grid.cols);
      if (column > 0) out.push(cell - 1);
      if (column < grid.cols - 1) out.push(cell + 1);
      return out;
    };
    const nextCells = () => (complete() || path.length - 1 >= grid.horizon ? []
      : neighbours(last()));
    // a cell next to the end extends the path (a path may cross itself); another cell of the
    // path cuts the path back to it
    const extend = (cell) => {
      if (nextCells().includes(cell)) path.push(cell);
      else if (path.includes(cell)) path = path.slice(0, path.lastIndexOf(cell) + 1);
      else {
        status.textContent = complete() ? "Your path has reached the goal: send it, or click one of its cells to change it."
          : "Take a cell next to the end of your path (outlined).";
        return;
      }
      redraw();
    };
    const redraw = () => {
      const paths = correction ? [{ walk: query.robot, kind: "under" }] : [];
      paths.push({ walk: path, kind: "main" });
      const svg = drawGrid(grid, { width: 460, paths, interactive: true,
                                   onCell: api.state.answered_by === "person" ? extend : null });
      for (const cell of nextCells()) {
        const rect = svg.querySelector(`rect[data-cell="${cell}"]`);
        rect.classList.add("allowed");
      }
      holder.replaceChildren(svg);
      submit.disabled = !complete() || !changed() || api.state.answered_by !== "person";
      text.textContent = `Your path: ${describeWalk(grid, path, { complete: false })}`;
      status.textContent = !complete() ? `Your path has ${path.length - 1} moves; the outlined cells continue it.`
        : !changed() ? "This is the robot's path: change it before you send it (click the cell where your change begins)."
          : "Your path reaches the goal: send it, or keep changing it.";
    };
    const submitPath = () => { if (complete() && changed()) api.answer({ cells: path }); };
    holder.addEventListener("keydown", (event) => {
      const moves = { ArrowUp: -grid.cols, ArrowDown: grid.cols, ArrowLeft: -1, ArrowRight: 1 };
      if (event.key in moves) {
        const column = last() % grid.cols;
        if ((event.key === "ArrowLeft" && column === 0) || (event.key === "ArrowRight" && column === grid.cols - 1)) return;
        const target = last() + moves[event.key];
        if (target >= 0 && target < grid.rows * grid.cols) extend(target);
      } else if (event.key === "Backspace" && path.length > 1) {
        path.pop();
        redraw();
      } else if (event.key === "Enter") submitPath();
      else return;
      event.preventDefault();
    });
    const undo = element("button", { type: "button", onclick: () => { if (path.length > 1) { path.pop(); redraw(); } } }, "Undo a step");
    const restart = element("button", { type: "button", onclick: () => { path = start(); redraw(); } }, "Start over");
    redraw();
    const intro = correction ? "The robot's path is drawn dashed, and your path on top of it. Click the cell of the path where your change begins, then draw onwards to G."
      : "Click the cells of your path one by one, from S to G (or use the arrow keys).";
    return element("div", {}, element("p", { class: "note" }, intro), holder, text, status, submit, undo, restart);
  }

  function render(container, query, api) {
    const grid = api.state.grid;
    const forms = {
      comparison: comparisonForm, proxy_reward: proxyForm, demonstration: drawForm, correction: drawForm,
      off: offForm, reward_punishment: rewardForm, language: languageForm, credit_assignment: creditForm,
      weak_comparison: weakForm, scale: scaleForm, rating: ratingForm, binary: binaryForm,
      set_valued: setValuedForm,
      ranking: (q, g) => rankingForm(q, (choice, name) => picture(g, q.choices[choice].walk, name, { width: 240 })),
    };
    const form = forms[query.kind];
    container.append(form ? form(query, grid, api) : element("p", {}, "This question has no form here."));
  }

  function describe(query, state) {
    const grid = state ? state.grid : window.rrcStudy.state.grid;
    return query.choices.map((choice, i) => (choice.walk ? `${choice.label || pathName(i)}: ${describeWalk(grid, choice.walk)}` : choice.label)).join(" ");
  }

  function legend(state) {
    const grid = state.grid;
    if (!grid || !grid.legend) return null;
    const items = Object.entries(grid.legend).filter(([, entry]) => entry.name);
    return element("section", { class: "legend", "aria-label": "The colours of the cells" },
      element("h3", {}, "The cells' colours and their letters"),
      element("ul", {}, ...items.map(([colour, entry]) => element("li", {},
        element("span", { class: "swatch", style: `background:${colour}`, "aria-hidden": "true" }, entry.letter),
        ` ${entry.letter ? `${entry.letter}: ` : ""}${entry.name}`))),
      element("p", { class: "note" }, "S marks the start and G the goal. Grids differ: a letter names a colour within one grid."));
  }

  function plan(state) {
    return picture(state.grid, state.plan, "The robot's plan", { width: 320 });
  }

  window.RRC.registerWorld("grid", { render, describe, legend, plan, describeWalk });
}());
