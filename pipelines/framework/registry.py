"""The figure registry: every figure, its ``make`` group, its steps and its known failures.

A figure is a module ``pipelines/<name>.py`` (or a package ``pipelines/<name>/``, its
``__init__.py``) with a Hydra entry ``main = hydra_entry(...)``. It registers itself there with
module-level constants, which the registry reads from the source without importing the module
(so listing the figures imports neither Hydra nor pandas):

``FIGURE`` (required)
    The name of its outputs: ``results/<FIGURE>/``, its image, its claims' figure.
``GROUP``
    The ``make`` target that runs it: ``"reproduce"`` (the paper's figures), ``"beyond"`` (the
    longer figures beyond the paper), or absent (run on its own: ``make figure NAME=<name>``).
``STEPS``
    Its command lines, each one of ``python -m pipelines.<step>``; ``{n_jobs}`` is replaced by
    the number of workers and ``{sweep}`` by its multirun folder (:attr:`Figure.sweep`, emptied
    before the steps run). By default one step, ``"<module> n_jobs={n_jobs}"``.
``KNOWN_FAILURES``
    Its claims this implementation checks and finds not to hold (each documented in
    docs/DECISIONS.md), as prefixes of the claims' text: ``make reproduce`` and ``make beyond``
    still report them as FAIL, but do not fail on them (``make verify`` stays strict).

The values must be literals (a string, a tuple or list of strings), assigned in the module or
imported from a module of the pipelines that assigns them (``from pipelines.fig4.config import
FIGURE``). A group's figures run in the order of their module names (the paper's: appendix_a,
fig2, ..., fig6_scenes); ``python -m pipelines.run_steps --group reproduce`` runs them, then
``pipelines.verify``. The report shows the paper's figures first, in that order
(:func:`report_order`).

``python -m pipelines.framework.registry`` prints the table.
"""

from __future__ import annotations

import ast
import functools
import sys
from dataclasses import dataclass
from pathlib import Path

GROUPS = ("reproduce", "beyond")
"""The ``make`` targets that run a group of figures (``make reproduce``, ``make beyond``)."""

_FIELDS = ("FIGURE", "GROUP", "STEPS", "KNOWN_FAILURES")


@dataclass(frozen=True)
class Figure:
    """One registered figure (see the module's docstring for what each field means)."""

    name: str
    module: str
    group: str = ""
    steps: tuple[str, ...] = ()
    known_failures: tuple[str, ...] = ()

    @property
    def sweep(self) -> str:
        """The multirun folder of its steps (``{sweep}``), relative to the working directory."""
        return f"outputs/multiruns/{self.name}/make"

    @property
    def claims_module(self) -> str:
        """The module that defines its ``claims(tables)``: the figure package's ``checks``
        module when it has one (``pipelines.fig4.checks``), else the figure's module."""
        return self.module + (".checks" if _source(self.module, "checks") else "")

    def commands(self, n_jobs: int = 2) -> list[str]:
        """Its steps, ``{n_jobs}`` and ``{sweep}`` filled in."""
        return [step.format(n_jobs=int(n_jobs), sweep=self.sweep) for step in self.steps]

    def known_failure_prefixes(self) -> list[str]:
        """Its known failures as ``pipelines.verify --known-failure`` takes them
        (``"<figure>: <claim prefix>"``)."""
        return [f"{self.name}: {claim}" for claim in self.known_failures]


def _roots() -> list[Path]:
    import pipelines

    return [Path(root) for root in pipelines.__path__]


def _source(module: str, submodule: str = "") -> Path | None:
    """The file of the module ``pipelines.<x>[.<y>...]`` (or of its ``submodule``); None if
    none."""
    name = module.removeprefix("pipelines.").replace(".", "/")
    for root in _roots():
        folder = root / name
        candidates = ([folder / f"{submodule}.py"] if submodule else
                      [root / f"{name}.py", folder / "__init__.py"])
        for path in candidates:
            if path.is_file():
                return path
    return None


def _literal(node: ast.expr, module: str, key: str):
    try:
        value = ast.literal_eval(node)
    except ValueError:
        raise ValueError(f"{module}.{key}: got {ast.unparse(node)}; allowed: a literal "
                         "(a string, or a tuple of strings)") from None
    strings = (value,) if key in ("FIGURE", "GROUP") else value
    if not isinstance(strings, tuple | list) or not all(isinstance(s, str) for s in strings):
        raise ValueError(f"{module}.{key}: got {value!r}; allowed: "
                         + ("a string" if key in ("FIGURE", "GROUP") else "a tuple of strings"))
    return value if key in ("FIGURE", "GROUP") else tuple(value)


def _is_entry(node: ast.expr) -> bool:
    """Whether ``node`` is a call of ``hydra_entry(...)``."""
    return (isinstance(node, ast.Call) and isinstance(node.func, ast.Name | ast.Attribute)
            and getattr(node.func, "id", getattr(node.func, "attr", "")) == "hydra_entry")


def _assigned(path: Path, module: str) -> tuple[dict, bool]:
    """The registry's constants ``path`` (the source of ``module``) assigns or imports from a
    module of the pipelines, and whether it assigns ``main = hydra_entry(...)``."""
    values, has_entry = {}, False
    for node in ast.parse(path.read_text(encoding="utf-8"), str(path)).body:
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("pipelines."):
            wanted = {alias.name for alias in node.names if alias.name in _FIELDS}
            source = _source(node.module) if wanted else None
            if source is not None and source != path:
                found, _ = _assigned(source, node.module)
                values.update({key: found[key] for key in wanted if key in found})
        targets = (node.targets if isinstance(node, ast.Assign) else
                   [node.target] if isinstance(node, ast.AnnAssign) and node.value else [])
        for target in targets:
            if isinstance(target, ast.Name) and target.id in _FIELDS:
                values[target.id] = _literal(node.value, module, target.id)
            has_entry |= (isinstance(target, ast.Name) and target.id == "main"
                          and _is_entry(node.value))
    return values, has_entry


def read_entry(path: Path, module: str) -> Figure | None:
    """The figure ``path`` (the source of ``module``) registers; None when it is no figure (it
    defines no ``FIGURE``, or no ``main = hydra_entry(...)``). ValueError (one line) for a value
    that is not a literal or a group not in :data:`GROUPS`."""
    values, has_entry = _assigned(path, module)
    if "FIGURE" not in values or not has_entry:
        return None
    group = values.get("GROUP", "")
    if group and group not in GROUPS:
        raise ValueError(f"{module}.GROUP: got {group!r}; allowed: one of {', '.join(GROUPS)}, "
                         "or no GROUP (a figure run on its own)")
    steps = values.get("STEPS") or (f"{module.removeprefix('pipelines.')} n_jobs={{n_jobs}}",)
    return Figure(values["FIGURE"], module, group, steps, values.get("KNOWN_FAILURES", ()))


@functools.cache
def _figures(roots: tuple[Path, ...]) -> tuple[Figure, ...]:
    found = {}
    for root in roots:
        for path in sorted([*root.glob("*.py"), *root.glob("*/__init__.py")]):
            name = path.stem if path.name != "__init__.py" else path.parent.name
            if name.startswith("_") or name == "framework" or name in found:
                continue
            entry = read_entry(path, f"pipelines.{name}")
            if entry is not None:
                found[name] = entry
    return tuple(found[name] for name in sorted(found))


def figures() -> list[Figure]:
    """Every registered figure, in the order of its module's name."""
    return list(_figures(tuple(_roots())))


def figure(name: str) -> Figure:
    """The figure named ``name`` (its ``FIGURE``, or its module's name)."""
    for entry in figures():
        if name in (entry.name, entry.module.removeprefix("pipelines.")):
            return entry
    raise ValueError(f"figure: got {name!r}; allowed: one of "
                     f"{', '.join(entry.name for entry in figures())}")


def group(name: str) -> list[Figure]:
    """The figures of the ``make`` group ``name`` (one of :data:`GROUPS`), in order."""
    if name not in GROUPS:
        raise ValueError(f"group: got {name!r}; allowed: one of {', '.join(GROUPS)}")
    return [entry for entry in figures() if entry.group == name]


def owner(image: str) -> str:
    """The figure an image (or a claims' figure name) belongs to: itself when it is a figure,
    else the figure whose name it extends (``fig4_soft`` is Figure 4's soft variant), else
    itself."""
    names = {entry.name for entry in figures()}
    if image in names:
        return image
    owners = [name for name in names if image.startswith(f"{name}_")]
    return max(owners, key=len) if owners else image


def report_order(names) -> list[str]:
    """``names`` (images, figures) in the report's order: the paper's figures (the
    ``reproduce`` group) in order, each followed by its other images, then the rest
    alphabetically."""
    names = set(names)
    paper = [entry.name for entry in group("reproduce")]

    def place(name: str) -> tuple:
        home = owner(name)
        return paper.index(home), name != home, name

    known = sorted((name for name in names if owner(name) in paper), key=place)
    return known + sorted(names - set(known))


def main(argv: list[str] | None = None) -> int:
    """Print one line per figure: name, group, claims module, steps."""
    del argv
    for entry in figures():
        print(f"{entry.name:15} {entry.group or '-':10} {entry.claims_module:30} "
              + " ; ".join(entry.commands()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
