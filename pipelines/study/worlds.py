"""The worlds a study asks about, as a person sees them: grids, paths, and what each choice is.

A study world holds the query sets that :func:`rrc.selection.candidate_queries` builds
candidates from, and says, for the page and for the record, how a query's choices ground in the
world: the cells each choice's trajectory visits (a *walk*: flat cells ``row * cols + col`` of
the set's grid), or a label and a colour. Two worlds:

- :class:`GridStudyWorld` (``env=rgb_worlds``): the first ``query_sets_per_world`` pairs of each
  training world, each a :class:`rrc.envs.gridworld.feedback.GridFeedbackEnvironment` (D-21). The
  grid shown is the part of the world its paths can reach; the robot's plan is the library path
  best under the posterior-mean reward; regret is taken on these query sets.
- :class:`LavaStudyWorld` (``env=lava_paper``): each scene of the lava world (Figure 5), whose
  trajectory set is the distinct paths planned for the rewards of the reward space, with the
  scene's off and correction feedback; the robot's plan is the path planned for the
  posterior-mean reward; regret is taken on the held-out layouts (as in Figures 5 and 6).

A drawn path (demonstration, correction) is read as the choice with its features: paths with
equal features are equal under every linear reward (D-7).

**The protocol** (:class:`StudyWorld`) is what the server, the sessions and the replay ask of a
world, so that a world of one's own needs code in one place (docs/howto/study-world.md):
its features and kinds, what the page draws for a query (:meth:`StudyWorld.view`, its
``world.type`` naming the page's script that draws it, ``RRC.registerWorld``), the candidate
queries, how an answer updates the belief, and the regret. :class:`StudyWorldBase` gives the
defaults (``rrc.selection.candidate_queries`` over ``query_sets``, ``belief.update``), which
the grid worlds use; :mod:`pipelines.study.flight` is a world of another kind.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from rrc.envs.gridworld import lava
from rrc.envs.gridworld.feedback import GROUNDED_KINDS, GridFeedbackEnvironment
from rrc.envs.gridworld.planning import Walk
from rrc.feedback import Feedback
from rrc.kinds import kinds_where
from rrc.selection import candidate_queries

WALK_KINDS = kinds_where(lambda spec: spec.form == "draw")
"""The kinds a person answers by drawing a path (the others by picking a choice): the kinds
whose study form is ``draw`` (:class:`rrc.kinds.KindSpec`)."""
FEATURE_TOLERANCE = 1e-9

SENTENCES = {
    "comparison": "Comparison: of the two paths shown, pick the one you prefer.",
    "demonstration": "Demonstration: draw the path you would take yourself, cell by cell from "
                     "the start to the goal.",
    "correction": "Correction: the robot shows its planned path; redraw the part you would "
                  "change (click the cell where your change begins, then draw onwards).",
    "off": "Off: the robot plays its path; press Stop to switch it off at the marked cell, "
           "where it then stays, or let it continue.",
    "language": "Language: pick the sentence that best says what the robot should do.",
    "reward_punishment": "Reward or punishment: reward the robot for the path it took (+1), or "
                         "punish it (-1).",
    "credit_assignment": "Credit assignment: pick the stretch of the robot's path that was "
                         "the best part of it.",
    "proxy_reward": "Proxy reward: pick the path whose behaviour is closest to what you want; "
                    "each is what the robot would do with another reward.",
    "ranking": "Ranking: put the paths in order, the one you like best first.",
    "rating": "Rating: say how good the robot's path is, on a scale from very bad to very good.",
    "binary": "Good or not: say whether the robot's path is a good one.",
    "weak_comparison": "Comparison with a tie: pick the path you prefer, or say they are about "
                       "the same.",
    "scale": "How much better: say which path is better, and by how much.",
    "set_valued": "Best or not: say whether the robot's path is the best of all the paths, or "
                  "another path is better.",
}
"""What each kind means, in one sentence (the page shows these)."""

SHOWN_ALONE = {
    "rating": "the library's paths are the references of its levels",
    "binary": "the library's quantile is its threshold",
    "set_valued": "every other path of the library is the other group",
}
"""The kinds whose question shows the robot's path alone, and why the other choices of their
query (the library's paths) are not drawn."""

GROUNDINGS = {
    "comparison": "two library paths; psi = identity (D-21)",
    "demonstration": "every path of the query set's library; psi = identity (D-21)",
    "correction": "the robot's path and the library paths nearest to it; psi = identity (D-21)",
    "off": "off = the robot's path stopped at the marked step and held there, continue = the "
           "robot's path (D-21, D-11)",
    "language": "each utterance grounds uniformly in the library paths consistent with it "
                "(D-21)",
    "reward_punishment": "+1 = the robot's path, -1 = uniform over the library (D-21)",
    "credit_assignment": "each stretch of consecutive moves of the robot's path (D-21)",
    "proxy_reward": "each proxy reward grounds in the library path optimal for it (D-21)",
    "ranking": "the robot's path and the library paths nearest to it, ranked (D-29)",
    "rating": "the robot's path rated against the library's paths as references (D-29)",
    "binary": "the robot's path good above the library's quantile (D-29)",
    "weak_comparison": "the robot's path against the nearest library path, with a margin of "
                       "about equal (D-29)",
    "scale": "the robot's path against the nearest library path, on margins (D-29)",
    "set_valued": "the group the best path is in: the robot's path, or one of the library's "
                  "other paths (D-29)",
}
LAVA_GROUNDINGS = {
    "comparison": "two of the paths planned for the rewards of the reward space; psi = "
                  "identity",
    "demonstration": "every distinct path planned for a reward of the reward space; psi = "
                     "identity",
    "correction": "the scene's fixed corrections of the robot's path (D-12)",
    "off": "off = the robot's path stopped at the scene's stop step and held, continue = the "
           "robot's path (D-11)",
}


class AnswerError(ValueError):
    """An answer the query cannot take (the server's 422), in one line."""


@dataclass(frozen=True)
class Choice:
    """What the page shows for one choice: a label, and the walk or colour it grounds in."""

    label: str
    walk: tuple[int, ...] | None = None
    colour: str | None = None

    def to_json(self) -> dict:
        return {"label": self.label, "walk": None if self.walk is None else list(self.walk),
                "colour": self.colour}


def hex_colour(rgb: np.ndarray) -> str:
    red, green, blue = (int(round(255 * float(np.clip(x, 0.0, 1.0)))) for x in rgb)
    return f"#{red:02x}{green:02x}{blue:02x}"


COLOUR_NAMES = {
    "red": (0.85, 0.1, 0.1), "orange": (0.9, 0.55, 0.1), "yellow": (0.95, 0.85, 0.15),
    "olive": (0.5, 0.5, 0.2), "green": (0.15, 0.7, 0.3), "teal": (0.1, 0.55, 0.55),
    "blue": (0.15, 0.3, 0.85), "purple": (0.5, 0.25, 0.7), "violet": (0.8, 0.2, 0.9),
    "pink": (0.92, 0.2, 0.55), "crimson": (0.7, 0.0, 0.35), "brown": (0.5, 0.3, 0.15),
    "grey": (0.5, 0.5, 0.5), "white": (0.95, 0.95, 0.95), "black": (0.1, 0.1, 0.1),
}
"""Names for colours, by their nearest RGB (what a page reads out instead of a hex code)."""


def colour_name(hex_value: str) -> str:
    """The name of :data:`COLOUR_NAMES` nearest to a ``#rrggbb`` colour."""
    rgb = np.array([int(hex_value[i:i + 2], 16) / 255 for i in (1, 3, 5)])
    names = list(COLOUR_NAMES)
    distances = [np.sum((rgb - np.array(COLOUR_NAMES[name])) ** 2) for name in names]
    return names[int(np.argmin(distances))]


def _adjacent(cells: list[int], cols: int) -> bool:
    rows, columns = np.divmod(np.asarray(cells), cols)
    return bool(np.all(np.abs(np.diff(rows)) + np.abs(np.diff(columns)) == 1))


def match_features(query: Feedback, features: np.ndarray) -> int:
    """The first choice of ``query`` whose features equal ``features``, or AnswerError."""
    close = np.all(np.abs(query.choice_features - features) <= FEATURE_TOLERANCE, axis=1)
    if not close.any():
        raise AnswerError(f"cells: the drawn path is none of the {query.n_choices} paths this "
                          f"{query.kind} offers; allowed: a path along the highlighted cells")
    return int(np.argmax(close))


def _check_walk(cells, start: int, n_cells: int, cols: int, longest: int) -> list[int]:
    if not isinstance(cells, list) or not cells or not all(
            isinstance(cell, int) and not isinstance(cell, bool) for cell in cells):
        raise AnswerError(f"cells: got {cells!r:.60}; allowed: a list of cell indices")
    if min(cells) < 0 or max(cells) >= n_cells:
        raise AnswerError(f"cells: a cell outside the grid; allowed: 0..{n_cells - 1}")
    if cells[0] != start:
        raise AnswerError(f"cells: the path starts in cell {cells[0]}; allowed: it starts at "
                          f"the start, cell {start}")
    if not _adjacent(cells, cols):
        raise AnswerError("cells: two consecutive cells are not neighbours; allowed: one step "
                          "up, down, left or right at a time")
    if len(cells) - 1 > longest:
        raise AnswerError(f"cells: {len(cells) - 1} moves; allowed: at most {longest}")
    return cells


def _legend(colours: list[str]) -> dict:
    """A letter and a name for each distinct colour of a grid (the page writes the letter on
    its cells: colour is never the only cue)."""
    names: dict[str, dict] = {}
    for colour in colours:
        if colour not in names:
            names[colour] = {"letter": "ABCDEFGHJKLMNPQRSTUVWXYZ"[len(names) % 24],
                             "name": colour_name(colour)}
    return names


def posterior_points(rewards: np.ndarray, weights: np.ndarray) -> list[list[float]]:
    """``[x, y, weight]`` per reward for the page's plot: for 3 features the azimuth
    ``atan2(w_1, w_0)`` and elevation ``asin(w_2)`` in degrees, for 2 the angle and weight."""
    directions = rewards / np.maximum(np.linalg.norm(rewards, axis=1, keepdims=True), 1e-300)
    angle = np.degrees(np.arctan2(directions[:, 1], directions[:, 0]))
    second = (np.degrees(np.arcsin(np.clip(directions[:, 2], -1, 1))) if rewards.shape[1] == 3
              else weights)
    return np.round(np.stack([angle, second, weights], axis=1), 6).tolist()


@runtime_checkable
class StudyWorld(Protocol):
    """What a study world gives the server, its sessions and the replay.

    Attributes
    ----------
    n_features : int
        The features of a choice (the reward space's dimension).
    kinds : tuple of str
        The kinds the world grounds (each with a form on the page).
    sentences, groundings : dict of str to str
        Per kind: the sentence the page shows, and what a choice grounds in (the record's
        ``grounding.description``).
    query_sets : list
        What the candidate queries come from (``query.source`` indexes it).
    page_scripts : tuple of str
        The scripts that draw the world on the page (paths under ``/static/``, listed by
        ``GET /api/study``): each calls ``RRC.registerWorld`` with the ``world.type`` of
        :meth:`view`.
    """

    n_features: int
    kinds: tuple
    sentences: dict
    groundings: dict
    query_sets: list
    page_scripts: tuple

    def grid(self, index: int) -> dict:
        """What query set ``index`` is called (``name``) and, for grids, its cells."""

    def plan(self, index: int, belief):
        """The robot's plan in query set ``index`` under ``belief``: a walk's cells, or the
        option it would choose (``pipelines.replay``'s ``plan.json``)."""

    def view(self, index: int, belief, true_reward) -> dict:
        """The page's drawing data for query set ``index`` under ``belief``: ``grid``,
        ``world`` (``{"type": <the name its page script registers>, ...}``) and the learner's
        internals ``plan`` and ``posterior`` (a participant's page gets them only with
        ``pages.show_internals``); ``true_reward`` or None."""

    def comparison(self, index: int, rows: tuple[int, int], beta: float) -> Feedback:
        """A comparison of query set ``index`` the page asks as it is (the practice question,
        an attention check): its choices ``rows``, or a world's whole set when its page shows
        the set whole."""

    def choice_name(self, index: int) -> str:
        """What the page calls choice ``index`` of a comparison ("path A", "flight B")."""

    def candidates(self, kinds, belief, *, beta: float, max_candidates: int,
                   min_weight: float) -> list:
        """The candidate queries of ``kinds`` (Feedback or QueryBatch, ``source`` set)."""

    def choices(self, query: Feedback, belief) -> list[Choice]:
        """What each choice of ``query`` shows (a label; a walk or a colour)."""

    def robot_walk(self, query: Feedback, belief) -> list[int]:
        """The robot's path shown with ``query`` ([] in a world without paths)."""

    def walk_answer(self, query: Feedback, cells) -> int:
        """The choice a drawn path answers (AnswerError when none)."""

    def walk_features(self, query: Feedback, cells) -> np.ndarray:
        """The features of a drawn path (``cells``) of one's own (AnswerError when it is no
        path of the query's set)."""

    def text_answer(self, query: Feedback, text) -> tuple[Feedback, dict]:
        """The answered feedback of words ``text`` and the metadata that reads them again."""

    def as_answered(self, asked: Feedback, kind: str) -> Feedback:
        """``asked`` as an answer of ``kind`` records it (the replay's check)."""

    def update(self, belief, feedback: Feedback, metadata: dict | None):
        """The belief after an answered ``feedback`` (and its record's ``metadata``)."""

    def regret(self, belief, true_reward: np.ndarray) -> float:
        """The regret of the robot's plan under ``belief`` for ``true_reward``."""


class StudyWorldBase:
    """The protocol's defaults: candidates from ``query_sets``, Eq. 6's update, no words, the
    grids' page script."""

    sentences = SENTENCES
    page_scripts = ("/static/grid_world.js",)

    def view(self, index: int, belief, true_reward) -> dict:
        return {"grid": self.grid(index), "world": {"type": "grid"},
                "plan": self.plan(index, belief), "posterior": {
            "features": self.n_features,
            "points": posterior_points(belief.rewards, belief.probabilities),
            "mean": posterior_points(belief.mean()[None], np.ones(1))[0][:2],
            "true": None if true_reward is None else posterior_points(
                np.asarray(true_reward)[None], np.ones(1))[0][:2]}}

    def comparison(self, index: int, rows: tuple[int, int], beta: float) -> Feedback:
        index %= len(self.query_sets)
        query_set = self.query_sets[index]  # a QuerySet, or the choices' features alone
        features = np.asarray(getattr(query_set, "features", query_set))
        rows = tuple(int(row) % len(features) for row in rows)
        return Feedback("comparison", features[list(rows)], beta=beta, source=index, shown=rows)

    def choice_name(self, index: int) -> str:
        return f"path {'ABCDEFGHIJ'[index]}"

    def walk_features(self, query: Feedback, cells) -> np.ndarray:
        raise AnswerError(f"cells: a {query.kind} in this world is not drawn; allowed: a "
                          "choice")

    def walk_answer(self, query: Feedback, cells) -> int:
        return match_features(query, self.walk_features(query, cells))

    def candidates(self, kinds, belief, *, beta: float, max_candidates: int,
                   min_weight: float) -> list:
        return candidate_queries(self.query_sets, kinds, belief, beta=beta,
                                 max_candidates=max_candidates, min_weight=min_weight)

    def text_answer(self, query: Feedback, text) -> tuple[Feedback, dict]:
        raise AnswerError(f"text: a {query.kind} in this world is answered without words; "
                          "allowed: a choice or a drawn path")

    def as_answered(self, asked: Feedback, kind: str) -> Feedback:
        return asked

    def update(self, belief, feedback: Feedback, metadata: dict | None):
        return belief.update(feedback)


class GridStudyWorld(StudyWorldBase):
    """The RGB worlds' query sets (see the module docstring).


    Parameters
    ----------
    environments : list of GridFeedbackEnvironment
        One per query set, with ``proxies`` for the proxy-reward kind.
    names : list of str
        What the page calls each query set (its world and start-goal pair).
    """

    n_features = 3
    groundings = GROUNDINGS
    kinds = tuple(kind for kind in GROUNDED_KINDS if kind in SENTENCES)
    """The kinds the RGB worlds ground that the page has a form for: Table 1's eight and
    ranking, rating, binary, weak comparison and scale (D-29); set-valued has none
    (:data:`pipelines.study.config.RGB_KINDS`)."""

    def __init__(self, environments: list[GridFeedbackEnvironment], names: list[str]):
        self.query_sets = environments
        self._grids = [{**self._grid(env), "name": name}
                       for env, name in zip(environments, names, strict=True)]
        self._colour_names = [self._utterance_colours(env) for env in environments]

    @staticmethod
    def _grid(env: GridFeedbackEnvironment) -> dict:
        library = env.library
        rows, cols = library.world.shape
        colours = [hex_colour(c) for c in library.world.cell_features]
        return {"rows": rows, "cols": cols, "start": library.start, "goal": library.goal,
                "colours": colours, "legend": _legend(colours),
                "lava": None, "horizon": library.horizon}

    @staticmethod
    def _utterance_colours(env: GridFeedbackEnvironment) -> list[str]:
        # the order of GridFeedbackEnvironment's utterances: colour k is the k-th distinct one
        distinct = np.unique(np.round(env.library.world.cell_features, 9), axis=0)
        return [hex_colour(colour) for colour in distinct]

    def grid(self, index: int) -> dict:
        return self._grids[index]

    def robot(self, index: int, belief) -> Walk:
        return self.query_sets[index].robot_trajectory(belief)

    def plan(self, index: int, belief) -> list[int]:
        """The robot's plan in query set ``index`` under ``belief`` (its cells)."""
        return list(self.robot(index, belief).cells)

    def choices(self, query: Feedback, belief) -> list[Choice]:
        """What each choice of ``query`` (from query set ``query.source``) grounds in."""
        env = self.query_sets[query.source]
        robot = self.robot(query.source, belief)
        kind = query.kind
        if kind in ("comparison", "demonstration"):
            return [Choice(f"path {i + 1}", env.library.walk(row).cells)
                    for i, row in enumerate(query.shown)]
        if kind == "correction":
            return [Choice("the robot's path" if i == 0 else f"another path {i}", walk.cells)
                    for i, walk in enumerate(env.deformations(robot))]
        if kind == "off":
            time = query.shown[0]
            # off's walk ends where the robot stops (it is held there until the path's end)
            return [Choice(f"Stop after move {time}", robot.cells[:time + 1]),
                    Choice("Let it continue", robot.cells)]
        if kind == "reward_punishment":
            return [Choice("Reward the robot", robot.cells), Choice("Punish the robot")]
        if kind == "credit_assignment":
            length = min(env.segment_length, len(robot))
            return [Choice(f"moves {i + 1} to {i + length}", robot[i:i + length].cells)
                    for i in range(query.n_choices)]
        if kind == "proxy_reward":
            return [Choice(f"behaviour {i + 1}", env.optimal_trajectory(proxy).cells)
                    for i, proxy in enumerate(env.proxies)]
        if kind == "ranking":
            return [Choice(f"path {'ABCDEFGHIJ'[i]}", walk.cells)
                    for i, walk in enumerate(env.deformations(robot)[:query.n_choices])]
        if kind in ("weak_comparison", "scale"):
            return [Choice(f"path {'AB'[i]}", walk.cells)
                    for i, walk in enumerate(env.deformations(robot)[:2])]
        if kind in SHOWN_ALONE:  # the others are the library: not drawn
            return [Choice("the robot's path", robot.cells)]
        return [self._utterance(label, query.source) for label in query.labels]  # language

    def _utterance(self, label: str, index: int) -> Choice:
        verb, colour = label.split(" ")
        text = "Go through" if verb == "through" else "Avoid"
        hex_value = self._colour_names[index][int(colour)]
        return Choice(f"{text} the {colour_name(hex_value)} cells", colour=hex_value)

    def robot_walk(self, query: Feedback, belief) -> list[int]:
        """The path the robot shows with ``query``: its plan in the query's set."""
        return self.plan(query.source, belief)

    def walk_features(self, query: Feedback, cells) -> np.ndarray:
        """The features of a drawn path (``cells``) in the query's set, or AnswerError: any
        path from the start that first reaches the goal at its end, within the horizon."""
        env = self.query_sets[query.source]
        library = env.library
        longest = library.horizon
        cells = _check_walk(cells, library.start, len(library.world.cell_features),
                            library.world.shape[1], longest)
        if cells[-1] != library.goal or library.goal in cells[:-1]:
            raise AnswerError(f"cells: the path must end when it first reaches the goal, cell "
                              f"{library.goal}; allowed: a path from the start to the goal")
        return env.trajectory_features(Walk(tuple(cells)))


    def regret(self, belief, true_reward: np.ndarray) -> float:
        """Mean over the query sets of ``r*(best path) - r*(the robot's plan)``."""
        regrets = []
        for env in self.query_sets:
            returns = env.library.features @ true_reward
            planned = int(np.argmax(env.library.features @ belief.mean()))
            regrets.append(returns.max() - returns[planned])
        return float(np.mean(regrets))


class LavaQuerySet:
    """One lava scene as a :class:`rrc.selection.QuerySet`: the distinct paths planned for
    ``rewards`` (comparisons and demonstrations), and the scene's off and correction."""

    def __init__(self, scene: lava.Scene, rewards: np.ndarray):
        self.scene = scene
        features, paths = lava.plan(scene.layout, rewards)
        _, first = np.unique(np.round(features, 9), axis=0, return_index=True)
        kept = np.sort(first)
        self.features = features[kept]
        self.paths = [self.walk(path) for path in paths[kept]]

    def walk(self, path: np.ndarray) -> tuple[int, ...]:
        """Flat cells of a ``path[step, 2]``, a held cell once (a walk does not stay)."""
        cols = self.scene.layout.shape[1]
        flat = [int(row) * cols + int(col) for row, col in np.asarray(path)]
        return tuple(cell for i, cell in enumerate(flat) if i == 0 or cell != flat[i - 1])

    def queries(self, kind: str, belief, beta: float) -> list:
        off, correction = lava.feedback_types(self.scene, beta, beta)
        if kind == "off":
            return [off]
        if kind == "correction":
            return [correction]
        raise ValueError(f"kinds: {kind!r} is not grounded by a lava scene; allowed: "
                         "comparison, demonstration, correction, off")


class LavaStudyWorld(StudyWorldBase):
    """The lava world's scenes (see the module docstring)."""

    n_features = 2
    kinds = tuple(LAVA_GROUNDINGS)  # pipelines.study.config.LAVA_KINDS
    groundings = LAVA_GROUNDINGS

    def __init__(self, scenes: list[lava.Scene], held_out: list[lava.LavaLayout],
                 rewards: np.ndarray):
        self.query_sets = [LavaQuerySet(scene, rewards) for scene in scenes]
        self.held_out = held_out

    def grid(self, index: int) -> dict:
        layout = self.query_sets[index].scene.layout
        rows, cols = layout.shape
        free, burning = "#e8e4d8", "#d9480f"
        return {"name": layout.name, "rows": rows, "cols": cols,
                "start": layout.start[0] * cols + layout.start[1],
                "goal": layout.goal[0] * cols + layout.goal[1],
                "colours": [burning if cell else free for cell in layout.lava.ravel()],
                "legend": {free: {"letter": "", "name": "ground"},
                           burning: {"letter": "L", "name": "lava"}},
                "lava": [bool(cell) for cell in layout.lava.ravel()],
                "horizon": layout.horizon}

    def plan(self, index: int, belief) -> list[int]:
        query_set = self.query_sets[index]
        _, paths = lava.plan(query_set.scene.layout, belief.mean()[None])
        return list(query_set.walk(paths[0]))

    def choices(self, query: Feedback, belief) -> list[Choice]:
        query_set = self.query_sets[query.source]
        scene = query_set.scene
        if query.kind in ("comparison", "demonstration"):
            return [Choice(f"path {i + 1}", query_set.paths[row])
                    for i, row in enumerate(query.shown)]
        if query.kind == "off":
            return [Choice(f"off at step {scene.stop_step}", query_set.walk(scene.off_path)),
                    Choice("continue", query_set.walk(scene.robot_path))]
        return [Choice(f"correction {i + 1}", query_set.walk(path))
                for i, path in enumerate(scene.corrections)]

    def robot_walk(self, query: Feedback, belief) -> list[int]:
        """The path the robot shows with ``query``: the scene's robot path for off and
        correction (Figure 5's), else its plan."""
        query_set = self.query_sets[query.source]
        if query.kind in ("off", "correction"):
            return list(query_set.walk(query_set.scene.robot_path))
        return self.plan(query.source, belief)

    def walk_features(self, query: Feedback, cells) -> np.ndarray:
        """The features of a drawn path in the query's scene, or AnswerError."""
        layout = self.query_sets[query.source].scene.layout
        rows, cols = layout.shape
        start = layout.start[0] * cols + layout.start[1]
        cells = _check_walk(cells, start, rows * cols, cols, layout.horizon)
        path = np.stack(np.divmod(np.asarray(cells), cols), axis=1)
        return lava.trajectory_features(layout, path)

    def regret(self, belief, true_reward: np.ndarray) -> float:
        """Mean over the held-out layouts of ``r*(its plan) - r*(the plan of the mean)``."""
        regrets = []
        for layout in self.held_out:
            features, _ = lava.plan(layout, np.stack([true_reward, belief.mean()]))
            returns = features @ true_reward
            regrets.append(returns[0] - returns[1])
        return float(np.mean(regrets))
