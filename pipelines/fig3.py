"""Figure 3: the RGB gridworlds (D-6) with their start-goal pairs, training and held out.

The worlds depend on the ``env`` group alone (conf/env/rgb_worlds.yaml), so Figure 4 uses
exactly the worlds drawn here. Tables: ``results``, the colour of every cell in tidy form
(world, split, row, column, red, green, blue), and ``pairs`` (world, split, pair, start and
goal coordinates, Manhattan distance); the figure is drawn from these tables alone.
"""

from __future__ import annotations

import numpy as np

from pipelines.framework import Base, Claim, Resources, hydra_entry, lazy, validator
from pipelines.groups import RGBWorlds, build_worlds

pd = lazy("pandas")

FIGURE = "fig3"
GROUP = "reproduce"
STEPS = ("fig3",)
CHANNELS = ("red", "green", "blue")


class Config(Base):
    env: RGBWorlds


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): every cell of every world."""
    env = config.env
    cells = env.height * env.width * (env.n_train + env.n_test)
    return Resources(8.0 * cells * 8, cells * (1 + env.n_regions), ("env.height", "env.width"))



def colour_rows(world, split: str) -> pd.DataFrame:
    rows, columns = np.divmod(np.arange(world.cell_features.shape[0]), world.shape[1])
    frame = pd.DataFrame(world.cell_features, columns=list(CHANNELS))
    frame.insert(0, "column", columns)
    frame.insert(0, "row", rows)
    frame.insert(0, "split", split)
    frame.insert(0, "world", world.name)
    return frame


def pair_rows(world, split: str) -> pd.DataFrame:
    starts = world.coordinates(world.start_goal_pairs[:, 0])
    goals = world.coordinates(world.start_goal_pairs[:, 1])
    return pd.DataFrame({
        "world": world.name, "split": split, "pair": np.arange(len(starts)),
        "start_row": starts[:, 0], "start_column": starts[:, 1],
        "goal_row": goals[:, 0], "goal_column": goals[:, 1],
        "distance": np.abs(starts - goals).sum(axis=1),
    })


def run(config: Config) -> dict[str, pd.DataFrame]:
    train, test = build_worlds(config.env)
    labelled = [(w, "train") for w in train] + [(w, "test") for w in test]
    return {
        "results": pd.concat([colour_rows(w, s) for w, s in labelled], ignore_index=True),
        "pairs": pd.concat([pair_rows(w, s) for w, s in labelled], ignore_index=True),
    }


def worlds_from_tables(tables: dict[str, pd.DataFrame]) -> list[dict]:
    """The plotting input of :func:`pipelines.plots.fig3.gridworld_panels`, from the tables."""
    worlds = []
    for name, cells in tables["results"].groupby("world", sort=False):
        height, width = cells["row"].max() + 1, cells["column"].max() + 1
        colours = np.zeros((height, width, 3))
        colours[cells["row"], cells["column"]] = cells[list(CHANNELS)].to_numpy()
        pairs = tables["pairs"][tables["pairs"]["world"] == name].sort_values("pair")
        worlds.append({
            "name": name, "split": cells["split"].iloc[0], "colours": colours,
            "pairs": pairs[["start_row", "start_column", "goal_row", "goal_column"]].to_numpy(),
        })
    return worlds


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig3 import gridworld_panels

    fig, _ = gridworld_panels(worlds_from_tables(tables))
    return {"fig3": fig}


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    cells, pairs = tables["results"], tables["pairs"]
    per_split = cells.groupby("split")["world"].nunique().to_dict()
    pairs_per_world = pairs.groupby("world")["pair"].nunique()
    layout = per_split.get("train", 0) >= 1 and per_split.get("test", 0) >= 1
    distinct = cells.groupby("world")[list(CHANNELS)].apply(lambda c: c.to_numpy().tobytes())
    return [
        Claim(FIGURE, "training and held-out worlds, each with its start-goal pairs",
              bool(layout and (pairs_per_world >= 1).all()),
              f"{per_split.get('train', 0)} training and {per_split.get('test', 0)} held-out "
              f"worlds; start-goal pairs per world: {sorted(set(pairs_per_world))}"),
        Claim(FIGURE, "every world has its own colours (generated from the seed)",
              bool(distinct.nunique() == len(distinct)),
              f"{distinct.nunique()} distinct colour images among {len(distinct)} worlds"),
    ]


main = hydra_entry(__name__, config_name="fig3")

if __name__ == "__main__":
    main()
