"""Figure 5's claims, checked on its tables alone."""

from __future__ import annotations

import numpy as np

from pipelines.fig5.config import FIGURE
from pipelines.fig5.tasks import MODELS
from pipelines.framework import Claim, lazy, margins_of, verdict
from rrc import stats

pd = lazy("pandas")


def _per_truth(tables):
    """Per scene: (beta0 grid, naive, metareasoning) with curves ``[true, beta0]``, and the
    tolerance of "equal"."""
    results = tables["results"]
    curves = {}
    for scene, part in results.groupby("scene", sort=False):
        wide = {model: part[part["model"] == model].pivot(
            index="true_index", columns="beta0", values="expected_regret").sort_index()
            for model in MODELS}
        curves[scene] = (wide["naive"].columns.to_numpy(float), wide["naive"].to_numpy(),
                         wide["metareasoning"].loc[wide["naive"].index].to_numpy())
    return curves, float(results["tolerance"].iloc[0])


def _equal_at_zero(tables) -> tuple[bool, str]:
    curves, tolerance = _per_truth(tables)
    parts, passed = [], True
    for scene, (beta0, naive, metareasoning) in curves.items():
        if beta0[0] != 0:
            return False, f"{scene}: the beta_0 grid does not start at 0"
        naive_zero, meta_zero = stats.mean(naive[:, 0]), stats.mean(metareasoning[:, 0])
        difference = abs(naive_zero - meta_zero)
        passed &= difference <= tolerance * max(1.0, abs(naive_zero))
        parts.append(f"{scene}: naive {naive_zero:.4f}, metareasoning {meta_zero:.4f}")
    return passed, "; ".join(parts) + f" at beta_0 = 0 (tolerance {tolerance:g})"


def _never_worse(tables) -> tuple[bool, str]:
    curves, _ = _per_truth(tables)
    parts, passed, gaps = [], True, []
    for scene, (beta0, naive, metareasoning) in curves.items():
        above = beta0 > 0
        ok, gap = stats.no_dip_beyond(naive[:, above], metareasoning[:, above])
        passed &= ok
        gaps.append(gap)
        worst = int(np.argmin(gap.mean))
        parts.append(f"{scene}: smallest naive - metareasoning over beta_0 > 0 is "
                     f"{gap.mean[worst]:.4f} +/- {gap.stderr[worst]:.4f} (beta_0 = "
                     f"{beta0[above][worst]:g})")
    return (*verdict(passed, f"paired over r*, failing only on a gap below 0 by more than "
                           f"{stats.NOISE_STDERRS:g} SE: " + "; ".join(parts), *gaps),
            [m for gap in gaps for m in margins_of(gap, -stats.NOISE_STDERRS)])


def _gap_grows(tables) -> tuple[bool, str]:
    curves, _ = _per_truth(tables)
    parts, passed, estimates, margins = [], True, [], []
    for scene, (beta0, naive, metareasoning) in curves.items():
        gap = naive - metareasoning  # [true, beta0]
        no_step_down, steps = stats.no_dip_beyond(gap[:, 1:], gap[:, :-1])
        rises, total = stats.rise_beyond(gap[:, -1], gap[:, 0])
        passed &= no_step_down and rises
        estimates += [steps, total]
        margins += [*margins_of(steps, -stats.NOISE_STDERRS), *margins_of(total)]
        worst = int(np.argmin(steps.mean))
        parts.append(
            f"{scene}: gap {stats.mean(gap[:, 0]):.4f} at beta_0 = {beta0[0]:g} -> "
            f"{stats.mean(gap[:, -1]):.4f} at {beta0[-1]:g} (rise {float(total.mean):.4f} +/- "
            f"{float(total.stderr):.4f}), smallest step {steps.mean[worst]:.2e} +/- "
            f"{steps.stderr[worst]:.2e}"
        )
    return (*verdict(passed, f"paired over r*: a rise beyond {stats.NOISE_STDERRS:g} SE from "
                           "the first to the last beta_0 and no step down beyond it: "
                           + "; ".join(parts), *estimates), margins)


def _lower_entropy(tables) -> tuple[bool, str]:
    beliefs = tables["beliefs"]
    entropy = beliefs.groupby(["scene", "model"], sort=False)["entropy"].first().unstack()
    passed = bool((entropy["metareasoning"] < entropy["naive"]).all())
    parts = [f"{scene}: {row['metareasoning']:.3f} vs naive {row['naive']:.3f} nats"
             for scene, row in entropy.iterrows()]
    return passed, "; ".join(parts)


def _rational_meta_choice(tables) -> tuple[bool, str]:
    shown = tables["beliefs"].groupby("scene", sort=False).first()
    expected = {"every_correction_crosses_lava": "off", "a_correction_avoids_lava": "correction"}
    parts = [f"{scene}: {row['feedback_type']} ({row['feedback_answer']})"
             for scene, row in shown.iterrows()]
    missing = [scene for scene in expected if scene not in shown.index]
    if missing:
        return False, f"the paper's scenes {missing} are not in this run"
    passed = all(shown.loc[scene, "feedback_type"] == kind for scene, kind in expected.items())
    return passed, "most probable feedback of r*: " + "; ".join(parts)


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    checks = [
        ("the human turns the robot off when every correction crosses lava, and corrects it "
         "when a correction avoids lava", _rational_meta_choice),
        ("naive and metareasoning robots have equal regret at beta_0 = 0", _equal_at_zero),
        ("the metareasoning robot's regret is at most the naive robot's for every beta_0 > 0",
         _never_worse),
        ("the metareasoning robot's advantage grows with beta_0", _gap_grows),
        ("the metareasoning belief has lower entropy than the naive belief in both layouts "
         "(beta_0 = 10)", _lower_entropy),
    ]
    return [Claim.check(FIGURE, text, lambda check=check: check(tables)) for text, check in checks]
