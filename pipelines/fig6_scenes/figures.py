"""Figure 6 across scenes: its figure, drawn from the merged table alone."""

from __future__ import annotations

from pipelines.fig6_scenes.config import FIGURE
from pipelines.fig6_scenes.tasks import scene_summary
from pipelines.framework import lazy
from rrc.misspecification import DECISION_RULES

pd = lazy("pandas")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig6_scenes import plot_scene_dependence

    summary = scene_summary(tables["results"])
    rules = [rule for rule in DECISION_RULES if rule in set(summary["rule"])]
    random = summary[summary["kind"] == "random"]
    committed = summary[summary["kind"] == "committed"]
    ks = sorted(int(k) for k in random["k"].unique())
    change = {(rule, k): 100 * part["relative_change"].to_numpy()
              for (rule, k), part in random.groupby(["rule", "k"])}
    first_rule = rules[0]
    kl = {int(k): part["kl_last"].to_numpy()
          for k, part in random[random["rule"] == first_rule].groupby("k")}
    committed_change = {rule: 100 * part["relative_change"].to_numpy()
                        for rule, part in committed.groupby("rule")}
    committed_kl = committed[committed["rule"] == first_rule]["kl_last"].to_numpy()
    fig, _ = plot_scene_dependence(change, kl, committed_change, committed_kl, rules, ks)
    return {FIGURE: fig}
