// The flight world of FlightPref (pipelines/study/flight.py): 3 flights, their 8 features in
// words; a person books one (a pick among the 3) or says in their own words what they want.
// Registered as RRC.registerWorld("flight") (study.js: what a world's script gets).
"use strict";

(() => {
  const { element, svgElement } = window.RRC;
  const FEATURE_NAMES = { arrival: "arrival before the meeting", american: "American", delta: "Delta",
    jetblue: "JetBlue", southwest: "Southwest", longest_stop: "longest stop", stops: "number of stops", price: "price" };
  const capital = (text) => text.replace(/^./, (c) => c.toUpperCase());

  function flightCard(api, flight, index) {
    const list = element("ul", {}, ...flight.words.map((words) => element("li", {}, words)));
    const pick = element("button", { type: "button", class: "primary", "data-flight": index,
      disabled: api.state.answered_by !== "person", onclick: () => api.answer({ choice: index }) },
      `Book ${flight.label}`);
    return element("section", { class: "choice flight", "aria-label": capital(flight.label) },
      element("h3", {}, capital(flight.label)), list, pick);
  }

  function textForm(api, world) {
    const box = element("textarea", { id: "flight-text", rows: 3, maxlength: world.max_text,
      "aria-describedby": "flight-text-help" });
    const help = element("p", { id: "flight-text-help", class: "note" },
      "For example: “I want the cheapest flight, and I don't mind a stop.” The assistant reads your words as what you like in a flight.");
    const submit = element("button", { type: "submit", class: "primary",
      disabled: api.state.answered_by !== "person" }, "Send my words");
    const form = element("form", { class: "flight-words" },
      element("label", { for: "flight-text" }, "Or say what you want, in your own words"), box, help, submit);
    form.addEventListener("submit", (event) => {
      event.preventDefault();
      if (box.value.trim()) api.answer({ text: box.value });
    });
    return form;
  }

  function describe(query, state) {
    const world = (state || window.rrcStudy.state).world;
    return world.flights.map((flight) => `${capital(flight.label)}: ${flight.words.join(", ")}.`).join(" ");
  }

  window.RRC.registerWorld("flight", {
    title() { return "Which flight would you book?"; },
    render(container, query, api) {
      const world = api.state.world;
      container.append(element("div", { class: "choices" },
        ...world.flights.map((flight, i) => flightCard(api, flight, i))));
      // words answer a pick (not an attention check: it names the flight to book)
      if (world.free_text && !query.attention) container.append(textForm(api, world));
    },
    describe,
    // The flight the assistant would book now (the learner's plan: shown with the internals).
    plan(state) {
      const flight = state.world.flights[state.plan];
      return element("p", {}, `The assistant would book ${flight.label} now (${flight.words.join(", ")}).`);
    },
    // The learned weights (the posterior mean): a bar per feature, with the true one if known.
    belief(state) {
      const { mean, true: truth, names } = state.posterior;
      const width = 330, row = 18, height = row * mean.length + 8, mid = 190, scale = 120;
      const svg = svgElement("svg", { width, height, role: "img",
        "aria-label": "The reward the assistant now believes in: " + mean.map((w, i) =>
          `${FEATURE_NAMES[names[i]] || names[i]} ${w.toFixed(2)}`).join(", ") });
      mean.forEach((w, i) => {
        const y = 4 + i * row;
        const label = svgElement("text", { class: "label", x: 2, y: y + 12 });
        label.textContent = FEATURE_NAMES[names[i]] || names[i];
        svg.append(label);
        svg.append(svgElement("rect", { x: w >= 0 ? mid : mid + w * scale, y: y + 2, width: Math.max(1, Math.abs(w) * scale),
          height: row - 6, fill: w >= 0 ? "#1a56db" : "#b00020" }));
        if (truth) svg.append(svgElement("line", { x1: mid + truth[i] * scale, x2: mid + truth[i] * scale, y1: y, y2: y + row - 2,
          stroke: "#111", "stroke-width": 2 }));
      });
      svg.append(svgElement("line", { class: "axis", x1: mid, y1: 0, x2: mid, y2: height }));
      return svg;
    },
  });
})();
