# rrc: reward-rational (implicit) choice. `make help` lists the targets.
# `make reproduce` and `make test` create the virtual environment (.venv) when it is missing and
# rebuild it when it is stale or broken (scripts/venv.sh), so a fresh machine with Python 3.11.2
# or newer and make needs nothing else (PYTHON=... picks the interpreter; default python3). The
# venv gets the exact versions of requirements.lock (the versions the figures were verified with,
# compiled for Python 3.11.2; `make lock` refreshes it from pyproject.toml's ranges).

# The interpreter that builds .venv: by default the one that built it, else python3 (a PYTHON
# given that differs from the one that built it rebuilds the venv).
PYTHON ?=
VENV   := .venv
PY     := $(VENV)/bin/python
N_JOBS ?= 2
export MPLBACKEND := Agg
# Parallelism is across tasks (joblib workers) and sweep jobs (the Hydra launcher), never nested
# BLAS threads: on small matrices extra BLAS threads only contend for the same cores.
export OMP_NUM_THREADS ?= 1
export OPENBLAS_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

.DEFAULT_GOAL := help
.PHONY: help venv lock test test-fast docs gallery fig2_scene_search reproduce appendix_a fig2 fig3 fig4 fig4_kinds beta_per_kind linear_domain fig5 fig6 report verify bench lint clean

help:  ## list the targets
	@grep -hE '^[a-zA-Z0-9_-]+:.*## ' $(MAKEFILE_LIST) | \
	  awk 'BEGIN {FS = ":.*## "}; {printf "  %-18s %s\n", $$1, $$2}'

# The environment is checked by scripts/venv.sh at every target that needs it: built when missing,
# rebuilt from scratch when the interpreter, requirements.lock or pyproject.toml differ from what
# it was built from, or when its last build failed or was interrupted (the stamp .venv/.installed
# records each). The build byte-compiles the venv; the project's own sources are byte-compiled
# here too, since this machine's PYTHONDONTWRITEBYTECODE=1 would make every process compile them.
venv:  ## create, check or repair the virtual environment in .venv (exact versions: requirements.lock)
	@scripts/venv.sh "$(PYTHON)" $(VENV)
	@$(PY) -m compileall -q rrc pipelines benchmarks >/dev/null

# The lock is compiled under the oldest supported interpreter (3.11.2, Debian 12's python3), so
# that every version it pins installs there: `make lock PYTHON=/usr/bin/python3`.
lock: venv  ## refresh requirements.lock (pip-compile under Python 3.11.2) from pyproject.toml's ranges and extras
	@$(PY) -c "import platform, sys; v = platform.python_version(); sys.exit(0 if v == '3.11.2' else \
	  'lock: the venv runs Python ' + v + '; allowed: 3.11.2, the oldest supported (make lock PYTHON=/usr/bin/python3)')"
	$(PY) -m pip install --quiet pip-tools
	$(VENV)/bin/pip-compile --quiet --upgrade --extra pipelines --extra study --extra slurm --extra docs --extra dev --strip-extras \
	  --no-emit-index-url --no-emit-trusted-host --no-emit-find-links \
	  --output-file requirements.lock pyproject.toml

# The suite runs in TEST_WORKERS pytest-xdist processes, a test file per process at a time
# (module fixtures run once; a file's subprocesses and worker pools stay in one process).
TEST_WORKERS ?= 2
test: venv  ## run the whole test suite (unit, property, config, pipeline smoke)
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile

test-fast: venv  ## run the tests not marked slow
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile -m "not slow"

# A real single-node SLURM cluster on this machine (root; installs slurm-wlm and munge when
# missing): Figure 6's sweep through hydra/launcher=slurm_cluster, checked against joblib, and an
# array task cancelled mid-run then resumed. The cluster goes down at the end, also on failure.
.PHONY: test-slurm
test-slurm: venv  ## run Figure 6's sweep on a local SLURM cluster (tests/test_slurm.py)
	@trap 'scripts/slurm-local.sh down' EXIT; \
	  scripts/slurm-local.sh up && eval "$$(scripts/slurm-local.sh env)" && \
	  RRC_SLURM_TEST=1 $(PY) -m pytest -q tests/test_slurm.py

# The study's page in Debian's Chromium, headless, through Playwright (tests/test_study_browser.py;
# no browser download): chromium is installed with apt-get when missing (root). Each test starts
# and stops its own server and browser.
.PHONY: test-browser
test-browser: venv  ## run the study's browser tests in Debian's Chromium (installs it when missing)
	@command -v chromium >/dev/null || { apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver; }
	RRC_BROWSER_TEST=1 $(PY) -m pytest -q tests/test_study_browser.py tests/test_study_browser_ops.py tests/test_docs_browser.py

# The figures, their make group, their steps and the claims they are known not to reproduce
# (docs/DECISIONS.md) are each figure's own: its GROUP, STEPS and KNOWN_FAILURES, read by the
# figure registry (pipelines/framework/registry.py; `python -m pipelines.framework.registry`
# prints it). `make reproduce` runs every figure of the group "reproduce" (the paper's: Appendix
# A, Figures 2-6 and Figure 6's two cheap extensions), `make beyond` those of "beyond", both in
# one Python process (pipelines/run_steps.py, so the imports and joblib's workers start once),
# each sweep's folder emptied first, then `pipelines.verify` with the known failures: still
# checked and reported as FAIL, they do not fail these targets; `make verify` stays strict.
RUN_STEPS := $(PY) -m pipelines.run_steps --n-jobs $(N_JOBS)

reproduce: venv  ## the paper's figures (Appendix A, Figures 2-6) at the paper's sizes, their claims checked, the report
	$(RUN_STEPS) --group reproduce

.PHONY: beyond all flightpref figure
beyond: venv  ## the beyond-the-paper figures that take minutes (fig4_kinds, beta_per_kind, linear_domain, flightpref), claims checked
	$(RUN_STEPS) --group beyond

all: venv  ## make reproduce, then make beyond, in one process
	$(RUN_STEPS) --group reproduce --group beyond

# One registered figure by its name, its steps as `make reproduce` runs them (a new figure needs
# no target of its own: `make figure NAME=<name>`).
figure: venv  ## one registered figure: make figure NAME=<name> [ARGS="key=value ..."]
	$(RUN_STEPS) --figure $(NAME) $(addprefix --override ,$(ARGS))

# Several figure targets on one command line (`make appendix_a fig2 fig3`) run as the figures of
# one process, in the order given, as `make reproduce` runs them (the imports and joblib's
# workers start once): the first of them runs every one given, and the others are then done.
# A target may draw more than one figure (FIGURES_OF_<target>, in order): make
# linear_domain_inquire draws the comparison in INQUIRE's two domains, linear_combo then
# linear_dynamical_system (D-42). A figure given twice runs once.
FIGURE_TARGETS := appendix_a fig2 fig3 fig4 fig4_kinds beta_per_kind linear_domain \
                  linear_domain_inquire linear_domain_inquire_lds flightpref fig5 fig6 \
                  fig6_adaptive fig6_scenes
FIGURES_OF_linear_domain_inquire := linear_domain_inquire linear_domain_inquire_lds
figures_named = $(foreach target,$(1),$(or $(FIGURES_OF_$(target)),$(target)))
unique = $(if $(1),$(firstword $(1)) $(call unique,$(filter-out $(firstword $(1)),$(1))))
GIVEN_FIGURES := $(strip $(call unique,$(call figures_named,$(filter $(FIGURE_TARGETS),$(MAKECMDGOALS)))))
# The figures target $(1) runs: every one given when it is the first given, none when it is a
# later one, else its own (alone, or as another target's prerequisite).
figures_of = $(if $(filter $(1),$(GIVEN_FIGURES)),$(if $(filter $(1),$(firstword $(GIVEN_FIGURES))),$(GIVEN_FIGURES)),$(call figures_named,$(1)))
run_figure = $(if $(call figures_of,$(1)),$(RUN_STEPS) $(addprefix --figure ,$(call figures_of,$(1))),@:)

appendix_a: venv  ## Appendix A: beta(eps) and the maximum-entropy check
	$(call run_figure,appendix_a)

fig2: venv  ## Figure 2: robot arm, proxy + improvement + comparison
	$(call run_figure,fig2)

fig3: venv  ## Figure 3: the eight RGB gridworlds
	$(call run_figure,fig3)

fig4: venv  ## Figure 4: active demonstrations vs comparisons vs both (and the soft variant)
	$(call run_figure,fig4)

fig4_kinds: venv  ## Beyond the paper: information gain among every feedback kind vs Figure 4's methods
	$(call run_figure,fig4_kinds)

beta_per_kind: venv  ## Beyond the paper: a beta per kind of feedback inferred with the reward (D-31)
	$(call run_figure,beta_per_kind)

linear_domain: venv  ## Beyond the paper: INQUIRE's linear_combo benchmark, rrc's methods beside INQUIRE's numbers (D-32)
	$(call run_figure,linear_domain)

.PHONY: linear_domain_inquire linear_domain_inquire_lds
linear_domain_inquire: venv  ## Beyond the paper: rrc's learner beside INQUIRE's, 3 teachers x 2 readings, in both INQUIRE domains (two steps), their own outputs (D-37, D-42; in no group)
	$(call run_figure,linear_domain_inquire)

linear_domain_inquire_lds: venv  ## Beyond the paper: the comparison in linear_dynamical_system alone, its own outputs (D-42; in no group)
	$(call run_figure,linear_domain_inquire_lds)

flightpref: venv  ## Beyond the paper: real people's words, FlightPref (Lin et al., ACL 2022), against the paper's numbers (D-35)
	$(call run_figure,flightpref)

fig5: venv  ## Figure 5: meta-choice in the lava gridworld
	$(call run_figure,fig5)

fig6: venv  ## Figure 6: misspecified beta_0, a Hydra multirun merged by the aggregator
	$(call run_figure,fig6)

.PHONY: fig6_adaptive
fig6_adaptive: venv  ## Beyond the paper: a robot that infers beta_0, against fixed beta_0
	$(call run_figure,fig6_adaptive)

.PHONY: fig6_scenes
fig6_scenes: venv  ## Figure 6 across 40 random lava scenes x k in {2, 3, 5} (D-15)
	$(call run_figure,fig6_scenes)

# Every claim under other seeds and settings (D-19): one Hydra multirun per figure and setting,
# N_JOBS jobs at once, each job's claims checked by pipelines.robustness into
# outputs/report/robustness.csv and the report's pass rates. A claim whose evidence lies within
# its own SE of its threshold at some variant is rated on seeds 0-9 instead (the sweeps named
# *-seeds10; pipelines.robustness names a near claim that has none), and one that passes at
# fewer than half of them is said not to hold (issue 30).
ROBUSTNESS := outputs/multiruns/robustness
SWEEP_INTO = -m hydra/launcher=joblib hydra.launcher.n_jobs=$(N_JOBS) n_jobs=1 progress=false \
  hydra.sweep.dir
.PHONY: robustness
robustness: venv  ## every claim at seeds 1-3 and other settings, near ones at seeds 0-9: pass rates (hours: the comparisons' seeds 0-9 alone are about 6 CPU h)
	rm -rf $(ROBUSTNESS)
	$(PY) -m pipelines.fig2 $(SWEEP_INTO)=$(ROBUSTNESS)/fig2-pool \
	  optimizer.pool_thetas=4,6,8,10,12,14,20
	$(PY) -m pipelines.fig4 $(SWEEP_INTO)=$(ROBUSTNESS)/fig4-count \
	  seed=1,2,3 reward_space.n=500,2000 soft=none
	$(PY) -m pipelines.fig4 $(SWEEP_INTO)=$(ROBUSTNESS)/fig4-noise \
	  seed=1,2,3 trajectories.noise_scale=0.25,0.5,1.0 soft=none
	$(PY) -m pipelines.fig4_kinds $(SWEEP_INTO)=$(ROBUSTNESS)/fig4_kinds-plans \
	  seed=1,2,3 decision_plans=held_out,training
	$(PY) -m pipelines.fig4_kinds $(SWEEP_INTO)=$(ROBUSTNESS)/fig4_kinds-seeds10 \
	  seed=0,1,2,3,4,5,6,7,8,9 decision_plans=held_out,training
	$(PY) -m pipelines.fig5 $(SWEEP_INTO)=$(ROBUSTNESS)/fig5-count \
	  reward_space.n=50,100,200
	$(PY) -m pipelines.fig5 $(SWEEP_INTO)=$(ROBUSTNESS)/fig5-beta \
	  human.beta_correction=0.5,3 human.beta_off=1,3
	$(PY) -m pipelines.fig5 $(SWEEP_INTO)=$(ROBUSTNESS)/fig5-rule \
	  robot.decision_rule=posterior,map,mean
	$(PY) -m pipelines.fig6 $(SWEEP_INTO)=$(ROBUSTNESS)/fig6-rule \
	  robot.decision_rule=posterior,map,mean
	$(PY) -m pipelines.fig6 $(SWEEP_INTO)=$(ROBUSTNESS)/fig6-count \
	  seed=1,2,3 reward_space.n=50,100,200
	$(PY) -m pipelines.fig6 $(SWEEP_INTO)=$(ROBUSTNESS)/fig6-beta \
	  seed=1,2,3 human.beta_correction=0.5,3
	$(PY) -m pipelines.fig6_adaptive $(SWEEP_INTO)=$(ROBUSTNESS)/fig6_adaptive-count \
	  seed=1,2,3 reward_space.n=50,100
	$(PY) -m pipelines.fig6_adaptive $(SWEEP_INTO)=$(ROBUSTNESS)/fig6_adaptive-beta \
	  seed=1,2,3 human.beta_correction=0.5,3
	$(PY) -m pipelines.fig6 $(SWEEP_INTO)=$(ROBUSTNESS)/fig6-seeds10 \
	  seed=0,1,2,3,4,5,6,7,8,9
	$(PY) -m pipelines.fig6_adaptive $(SWEEP_INTO)=$(ROBUSTNESS)/fig6_adaptive-seeds10 \
	  seed=0,1,2,3,4,5,6,7,8,9
	$(PY) -m pipelines.fig6_scenes $(SWEEP_INTO)=$(ROBUSTNESS)/fig6_scenes-seed \
	  seed=1,2,3 generator.rows.high=5,7
	$(PY) -m pipelines.fig6_scenes $(SWEEP_INTO)=$(ROBUSTNESS)/fig6_scenes-beta \
	  seed=1,2,3 human.beta_correction=0.5,3
	$(PY) -m pipelines.fig6_scenes $(SWEEP_INTO)=$(ROBUSTNESS)/fig6_scenes-seeds10 \
	  seed=0,1,2,3,4,5,6,7,8,9
	$(PY) -m pipelines.linear_domain $(SWEEP_INTO)=$(ROBUSTNESS)/linear_domain-seed \
	  seed=1,2,3 runs=5 runs_per_other_reward=1
	$(PY) -m pipelines.linear_domain $(SWEEP_INTO)=$(ROBUSTNESS)/linear_domain-seeds10 \
	  seed=0,1,2,3,4,5,6,7,8,9 runs=5 runs_per_other_reward=1
	@# the comparisons are most of the time: about 1,000 CPU s a seed in linear_combo and 860-1,960
	@# in linear_dynamical_system (9 and 7-18 min on 2 workers); their seeds 1 and 2 are computed
	@# once (the -seeds10 sweeps read their tasks back)
	$(PY) -m pipelines.linear_domain_inquire $(SWEEP_INTO)=$(ROBUSTNESS)/linear_domain_inquire-seed \
	  seed=1,2
	$(PY) -m pipelines.linear_domain_inquire_lds $(SWEEP_INTO)=$(ROBUSTNESS)/linear_domain_inquire_lds-seed \
	  seed=1,2
	$(PY) -m pipelines.linear_domain_inquire $(SWEEP_INTO)=$(ROBUSTNESS)/linear_domain_inquire-seeds10 \
	  seed=0,1,2,3,4,5,6,7,8,9
	$(PY) -m pipelines.linear_domain_inquire_lds $(SWEEP_INTO)=$(ROBUSTNESS)/linear_domain_inquire_lds-seeds10 \
	  seed=0,1,2,3,4,5,6,7,8,9
	$(PY) -m pipelines.flightpref $(SWEEP_INTO)=$(ROBUSTNESS)/flightpref-seed \
	  seed=1,2,3
	$(PY) -m pipelines.robustness $(ROBUSTNESS)

# The site's reproduction report is committed (docs/figures/, docs/report-claims.md), so
# `make docs` needs no outputs/; refresh it with `make gallery` after `make reproduce`.
gallery: venv  ## copy outputs/figures/*.png into docs/figures/, the claims into docs/report-claims.md
	mkdir -p docs/figures
	cp outputs/figures/*.png docs/figures/
	$(PY) scripts/docs_report.py outputs/report/claims.csv docs/report-claims.md

# The reference site (mkdocs.yml): strict, so a broken link or reference, a missing page or a
# docstring warning fails the build. NO_MKDOCS_2_WARNING silences the theme's release banner.
docs: venv  ## build the documentation site into site/ (mkdocs build --strict)
	NO_MKDOCS_2_WARNING=1 $(PY) -m mkdocs build --strict

# Search needs the site served over HTTP (a browser runs the search index in a web worker, which
# it refuses to start from a file:// page): `make serve-docs`, then open http://127.0.0.1:8000.
.PHONY: serve-docs
DOCS_PORT ?= 8000
serve-docs: docs  ## build the site, then serve it on http://127.0.0.1:$(DOCS_PORT) (search works there)
	$(PY) -m http.server --bind 127.0.0.1 --directory site $(DOCS_PORT)

fig2_scene_search: venv  ## re-run the seeded search that placed Figure 2's tables and humans (D-17; minutes)
	$(PY) -m pipelines.fig2.scene_search --seed 0

report: venv  ## rebuild outputs/report/index.html from the saved figures and claims
	$(PY) -m pipelines.report

verify: venv  ## re-check every claim from the saved results; non-zero exit if one fails
	$(PY) -m pipelines.verify

bench: venv  ## run the benchmarks (each against a reference implementation in the same run)
	$(PY) -m benchmarks

lint: venv  ## ruff check
	$(VENV)/bin/ruff check .

.PHONY: typecheck
typecheck: venv  ## mypy on the library rrc/ ([tool.mypy] in pyproject.toml)
	$(VENV)/bin/mypy

clean:  ## remove generated outputs and caches (keeps .venv)
	rm -rf outputs/runs outputs/multiruns outputs/cache outputs/figures outputs/report outputs/results
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +
	rm -rf .pytest_cache .ruff_cache .hypothesis site
