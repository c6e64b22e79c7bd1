"""Modules imported at their first use, so that a refused command line stays fast.

A pipeline's validation needs Hydra, OmegaConf, pydantic and numpy only; pandas, joblib,
matplotlib and scipy's solvers cost about a CPU second more to import and are needed once a
run starts. ``pd = lazy("pandas")`` at the top of a module reads as ``import pandas as pd``
and imports pandas at the first attribute (``pd.DataFrame``); until then ``pandas`` is not in
``sys.modules``. Annotations are strings (``from __future__ import annotations``), so
``-> pd.DataFrame`` imports nothing.

Examples
--------
>>> json = lazy("json")
>>> json.dumps([1, 2])
'[1, 2]'
>>> json
<lazy module 'json'>
"""

from __future__ import annotations

import importlib
from typing import Any


class LazyModule:
    """Stands for the module ``name``; every attribute is the imported module's."""

    __slots__ = ("_name", "_module")

    def __init__(self, name: str):
        self._name = name
        self._module: Any = None

    def __getattr__(self, attribute: str) -> Any:
        if self._module is None:  # imported once; later attributes are plain lookups
            self._module = importlib.import_module(self._name)
        return getattr(self._module, attribute)

    def __repr__(self) -> str:
        return f"<lazy module {self._name!r}>"


def lazy(name: str) -> LazyModule:
    """The module ``name``, imported when one of its attributes is first read."""
    return LazyModule(name)
