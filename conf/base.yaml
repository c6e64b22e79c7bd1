# Shared by every pipeline: each primary config lists `- base` first in its defaults.
seed: 0            # root of np.random.SeedSequence(seed).spawn(n_tasks): one stream per task
n_jobs: 2          # joblib workers for the tasks of a run (1 runs in-process)
progress: true     # tqdm progress bar on stderr (shown only when stderr is a terminal)
allow_negative_beta: false  # true: a rationality coefficient (a Beta key) may be < 0 on purpose
allow_large: false # true: run past the resource estimate's bounds (memory, 1000 x the paper's work)

paths:
  outputs: outputs # everything generated; relative to the working directory

hydra:
  job:
    chdir: false   # pipelines resolve paths against the directory they were started from
    name: ${.config_name}  # the log file is <pipeline>.log (not the entry module's name)
  run:
    # microseconds, so that quick successive runs never share a folder
    dir: ${paths.outputs}/runs/${hydra.job.config_name}/${now:%Y-%m-%d_%H-%M-%S-%f}
  sweep:
    dir: ${paths.outputs}/multiruns/${hydra.job.config_name}/${now:%Y-%m-%d_%H-%M-%S-%f}
    subdir: ${hydra.job.num}
