"""The example figure of docs/howto/add-a-figure.md, tested as its how-to says.

First its smoke test, in this process: its two config files are added to a copy of the project's
conf/, then the test steps run (compose the smoke preset, validate, run, check the claims, draw).
A figure's real test (tests/test_<name>.py) does the same on conf/ itself, composing with
``conftest.smoke_config``.

Then end to end, as a contributor adds it: a copy of the project's ``pipelines/`` and ``conf/``
with the figure's three files added (its module, its config, its smoke preset) and nothing
else; the figure registry lists it, and ``python -m pipelines.run_steps --figure my_figure``
runs its registered step (its tasks, its table, its plot, its claims, the report), then
``pipelines.verify`` re-checks its claims from the saved results.
"""

import importlib.util
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pandas as pd
from hydra import compose, initialize_config_dir

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
spec = importlib.util.spec_from_file_location("my_figure", HERE / "my_figure.py")
my_figure = importlib.util.module_from_spec(spec)
sys.modules["my_figure"] = my_figure                     # run_tasks finds FIGURE through it
spec.loader.exec_module(my_figure)

with tempfile.TemporaryDirectory() as folder:
    conf = Path(folder) / "conf"
    shutil.copytree(ROOT / "conf", conf)
    shutil.copy(HERE / "conf" / "my_figure.yaml", conf)
    shutil.copy(HERE / "conf" / "experiment" / "my_figure_smoke.yaml", conf / "experiment")
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        cfg = compose("my_figure", overrides=["experiment=my_figure_smoke", "n_jobs=1",
                                              "progress=false", f"paths.outputs={folder}"])
        # --8<-- [start:test]
        config = my_figure.validate(cfg)                  # the schema accepts the config
        tables = my_figure.run(config)                    # run works on the validated model
        assert list(tables) == ["results"] and not tables["results"].empty
        claims = my_figure.claims(tables)
        assert claims and all(claim.passed for claim in claims), claims
        assert list(my_figure.plot(tables)) == ["my_figure"]
        # --8<-- [end:test]
print(f"{len(tables['results'])} rows; {claims[0].claim}: {claims[0].evidence}")

with tempfile.TemporaryDirectory() as folder:
    project = Path(folder)
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(ROOT / "pipelines", project / "pipelines", ignore=ignore)
    shutil.copytree(ROOT / "conf", project / "conf", ignore=ignore)
    # --8<-- [start:files]
    shutil.copy(HERE / "my_figure.py", project / "pipelines" / "my_figure.py")
    shutil.copy(HERE / "conf" / "my_figure.yaml", project / "conf" / "my_figure.yaml")
    shutil.copy(HERE / "conf" / "experiment" / "my_figure_smoke.yaml",
                project / "conf" / "experiment" / "my_figure_smoke.yaml")
    # --8<-- [end:files]

    def python(*arguments: str) -> str:
        """``python <arguments>`` in the copy (its ``pipelines`` first on the path)."""
        done = subprocess.run([sys.executable, *arguments], cwd=project, capture_output=True,
                              text=True, timeout=600, check=False)
        assert done.returncode == 0, done.stdout + done.stderr
        return done.stdout

    # --8<-- [start:run]
    listed = python("-m", "pipelines.framework.registry")
    assert any(line.split()[:2] == ["my_figure", "beyond"] for line in listed.splitlines())
    python("-m", "pipelines.run_steps", "--figure", "my_figure", "--n-jobs", "2",
           "--override", "experiment=my_figure_smoke", "--override", "progress=false")
    outputs = project / "outputs"
    assert list((outputs / "cache" / "tasks" / "my_figure").glob("*.csv"))   # its tasks
    results = pd.read_csv(outputs / "results" / "my_figure" / "results.csv")  # its table
    assert {"beta", "ground_truth", "iteration", "entropy"} <= set(results.columns)
    assert (outputs / "figures" / "my_figure.png").is_file()                  # its plot
    checked = pd.read_csv(outputs / "report" / "claims.csv")                  # its claims
    assert (checked["figure"] == "my_figure").any() and checked["passed"].all()
    verified = python("-m", "pipelines.verify", "--outputs", "outputs")       # re-checked
    assert "PASS  my_figure: at every beta the mean entropy falls" in verified
    # --8<-- [end:run]
print(verified.strip().splitlines()[-1])
