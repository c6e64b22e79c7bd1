# The reference site: `make docs` builds it into site/ with `mkdocs build --strict`, so a broken
# link, a missing page or a docstring warning fails the build.
site_name: rrc
site_description: Reward-rational (implicit) choice, a reference implementation and the pipelines that reproduce the paper's figures
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  /_ext/
  /snippets/
  /report-claims.md

theme:
  name: material
  font: false  # the system's fonts: the site loads nothing from outside
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
      dedent_subsections: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 1
            show_root_full_path: true
            show_signature_annotations: true
            members_order: source
            merge_init_into_class: true
            show_submodules: false
            filters: ["!^_"]
            extensions:
              - docs/_ext/sphinx_roles.py:SphinxRoles

nav:
  - Home: index.md
  - Concepts: concepts.md
  - "Tutorial: your own problem": tutorial.md
  - How-to:
      - Ask for rankings, ratings and other answers: howto/ask-other-answers.md
      - Generate candidates and ask in batches: howto/generate-candidates-and-batches.md
      - Save and read feedback: howto/save-and-read-feedback.md
      - Add a feedback kind: howto/add-a-feedback-kind.md
      - Add a scorer: howto/add-a-scorer.md
      - Add an environment: howto/add-an-environment.md
      - Add a figure: howto/add-a-figure.md
      - Add a study world: howto/study-world.md
  - Running the pipelines: running.md
  - Configuration: CONFIG.md
  - Running a study: study.md
  - Reproduction report: report.md
  - Decisions: DECISIONS.md
  - Reliability: RELIABILITY.md
  - Tests and benchmarks: benchmarks.md
  - Changes: CHANGELOG.md
  - "Peer protocol: INQUIRE's linear_combo": linear_domain.md
  - "Real people's words: FlightPref": flightpref.md
  - Architecture: ARCHITECTURE.md
  - API reference:
      - rrc: reference/rrc.md
      - rrc.feedback: reference/rrc.feedback.md
      - rrc.choice: reference/rrc.choice.md
      - rrc.answers: reference/rrc.answers.md
      - rrc.kinds: reference/rrc.kinds.md
      - rrc.belief: reference/rrc.belief.md
      - rrc.particles: reference/rrc.particles.md
      - rrc.reward_space: reference/rrc.reward_space.md
      - rrc.selection: reference/rrc.selection.md
      - rrc.selection.kernels: reference/rrc.selection.kernels.md
      - rrc.selection.kernels.counts: reference/rrc.selection.kernels.counts.md
      - rrc.selection.kernels.gains: reference/rrc.selection.kernels.gains.md
      - rrc.selection.kernels.pair_gains: reference/rrc.selection.kernels.pair_gains.md
      - rrc.selection.kernels.leave_one_out: reference/rrc.selection.kernels.leave_one_out.md
      - rrc.selection.kernels.decisions: reference/rrc.selection.kernels.decisions.md
      - rrc.selection.query_batch: reference/rrc.selection.query_batch.md
      - rrc.selection.scorers: reference/rrc.selection.scorers.md
      - rrc.selection.candidates: reference/rrc.selection.candidates.md
      - rrc.selection.generators: reference/rrc.selection.generators.md
      - rrc.selection.best: reference/rrc.selection.best.md
      - rrc.selection.best_batch: reference/rrc.selection.best_batch.md
      - rrc.learning: reference/rrc.learning.md
      - rrc.meta: reference/rrc.meta.md
      - rrc.misspecification: reference/rrc.misspecification.md
      - rrc.metrics: reference/rrc.metrics.md
      - rrc.stats: reference/rrc.stats.md
      - rrc.io: reference/rrc.io.md
      - rrc.envs.gridworld.world: reference/rrc.envs.gridworld.world.md
      - rrc.envs.gridworld.planning: reference/rrc.envs.gridworld.planning.md
      - rrc.envs.gridworld.feedback: reference/rrc.envs.gridworld.feedback.md
      - rrc.envs.gridworld.lava: reference/rrc.envs.gridworld.lava.md
      - rrc.envs.arm.kinematics: reference/rrc.envs.arm.kinematics.md
      - rrc.envs.arm.features: reference/rrc.envs.arm.features.md
      - rrc.envs.arm.planning: reference/rrc.envs.arm.planning.md
