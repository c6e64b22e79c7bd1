"""FlightPref's data: the released files (data/flightpref/), their checksums checked, as games
of rounds."""

from __future__ import annotations

import hashlib
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipelines.framework import CONF_DIR, ConfigError

CHECKSUMS = {
    "train.json": "d270986be41fbdc1a058e19ef08d2371b77b7b1d570d92b3295b4d9091a7f8e3",
    "eval.json": "5b504b16453dac64ed80aa426de2c75f843621245251289b83e74a83bc7502f5",
    "eval_sets.npy": "a65f3167edd7fc585f55ef0ba16f3f71d81c745c24777c92f6b4c86f9523368c",
}
"""sha256 of the released files (data/flightpref/SHA256SUMS)."""
REPO_ROOT = CONF_DIR.parent


@dataclass(frozen=True)
class Round:
    options: np.ndarray          # (3, 8)
    utterance: str | None
    optimal_index: int
    final_correct: bool          # train.json has no such key: True


@dataclass(frozen=True)
class Game:
    reward: np.ndarray           # (8,)
    rounds: tuple[Round, ...]


@dataclass(frozen=True)
class FlightPref:
    train: tuple[Game, ...]
    eval: tuple[Game, ...]
    eval_sets: np.ndarray        # (1000, 3, 8)


def data_folder(path: str) -> Path:
    folder = Path(path)
    return folder if folder.is_absolute() else REPO_ROOT / folder


def _checked_bytes(folder: Path, name: str) -> bytes:
    path = folder / name
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ConfigError(f"{path}: got {error.strerror or 'an unreadable file'}; allowed: the "
                          f"FlightPref release's {name} (sha256 {CHECKSUMS[name][:12]}...)"
                          ) from None
    digest = hashlib.sha256(data).hexdigest()
    if digest != CHECKSUMS[name]:
        raise ConfigError(f"{path}: got sha256 {digest[:12]}...; allowed: the FlightPref "
                          f"release's {name} (sha256 {CHECKSUMS[name][:12]}...)")
    return data


def _games(data: bytes) -> tuple[Game, ...]:
    return tuple(Game(np.asarray(game["reward_function"], dtype=float), tuple(
        Round(np.asarray(r["options"], dtype=float), r["utterance"], int(r["optimal_index"]),
              bool(r.get("final_correct", True))) for r in game["rounds"]))
        for game in json.loads(data))


def load(folder: str | Path) -> FlightPref:
    """The three files of ``folder``, each checked against :data:`CHECKSUMS` (a missing or
    altered file is one line, a :class:`ConfigError`)."""
    folder = data_folder(str(folder))
    train, held_out = (_games(_checked_bytes(folder, name)) for name in ("train.json",
                                                                         "eval.json"))
    sets = np.load(io.BytesIO(_checked_bytes(folder, "eval_sets.npy")))
    return FlightPref(train, held_out, sets)


def scored_rounds(game: Game) -> list[Round]:
    """The rounds the paper's script scores: an utterance and ``final_correct``."""
    return [r for r in game.rounds if r.utterance is not None and r.final_correct]
