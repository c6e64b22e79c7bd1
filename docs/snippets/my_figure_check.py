"""The smoke test of the example figure of docs/howto/add-a-figure.md, as a script.

Its two config files are added to a copy of the project's conf/, then the test steps run:
compose the smoke preset, validate, run, check the claims, draw. A figure's real test
(tests/test_<name>.py) does the same on conf/ itself, composing with ``conftest.smoke_config``.
"""

import importlib.util
import shutil
import sys
import tempfile
from pathlib import Path

from hydra import compose, initialize_config_dir

HERE = Path(__file__).resolve().parent
spec = importlib.util.spec_from_file_location("my_figure", HERE / "my_figure.py")
my_figure = importlib.util.module_from_spec(spec)
sys.modules["my_figure"] = my_figure                     # run_tasks finds FIGURE through it
spec.loader.exec_module(my_figure)

with tempfile.TemporaryDirectory() as folder:
    conf = Path(folder) / "conf"
    shutil.copytree(HERE.parents[1] / "conf", conf)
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
