// The flight world of FlightPref (pipelines/study/flight.py): 3 flights, their 8 features in
// words; a person books one (a pick among the 3) or says in their own words what they want.
"use strict";

(() => {
  const FEATURE_NAMES = { arrival: "arrival before the meeting", american: "American", delta: "Delta",
    jetblue: "JetBlue", southwest: "Southwest", longest_stop: "longest stop", stops: "number of stops", price: "price" };

  function flightCard(api, flight, index, query, booked) {
    const { element } = api;
    const list = element("ul", {}, ...flight.words.map((words) => element("li", {}, words)));
    const pick = element("button", { type: "button", class: "primary", "data-flight": index,
      onclick: () => api.answer({ choice: index }) }, `Book ${flight.label}`);
    const title = element("h3", {}, flight.label + (booked === index ? " (the assistant's pick now)" : ""));
    return element("div", { class: "choice flight", role: "group", "aria-label": flight.label }, title, list, pick);
  }

  function textForm(api, world) {
    const { element } = api;
    const box = element("textarea", { id: "flight-text", rows: 3, cols: 48, maxlength: world.max_text,
      "aria-describedby": "flight-text-help" });
    const help = element("p", { id: "flight-text-help", class: "note" },
      "For example: “I want the cheapest flight, and I don't mind a stop.” The assistant reads your words as what you like in a flight.");
    const submit = element("button", { type: "submit", class: "primary" }, "Send my words");
    const form = element("form", { class: "flight-words" },
      element("label", { for: "flight-text" }, "Or say what you want, in your own words"), box, help, submit);
    form.addEventListener("submit", (event) => {
      event.preventDefault();
      if (box.value.trim()) api.answer({ text: box.value });
    });
    return form;
  }

  window.RRC.registerWorld("flight", {
    render(container, query, api) {
      const world = api.state.world;
      document.getElementById("kind-title").textContent = "Which flight would you book?";
      document.getElementById("kind-sentence").textContent = world.free_text
        ? "Book one of the three flights, or tell the assistant what you want in a flight."
        : "Book one of the three flights.";
      container.append(element("div", { class: "choices" },
        ...world.flights.map((flight, i) => flightCard(api, flight, i, query, world.booked))));
      if (world.free_text) container.append(textForm(api, world));
      function element(...args) { return api.element(...args); }
    },
    describe(query, state) {
      const world = state.world;
      const flight = world.flights[world.booked];
      return document.createTextNode(
        `The assistant would book ${flight.label} now (${flight.words.join(", ")}).`);
    },
    // The learned weights (the posterior mean): a bar per feature, with the true one if known.
    belief(state, { svgElement }) {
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
