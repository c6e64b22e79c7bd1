# A SLURM preset for the project's sweeps (hydra-submitit-launcher): every job of a multirun
# becomes one task of a SLURM job array, e.g.
#   python -m pipelines.fig6 -m human.beta0_star=0,2.5,5,7.5 hydra/launcher=slurm_cluster \
#       hydra.launcher.partition=<partition> hydra.sweep.dir=outputs/multiruns/fig6/cluster
#   python -m pipelines.aggregate outputs/multiruns/fig6/cluster --pipeline fig6
# The aggregator reads the job folders only, so it runs the same after any launcher.
# submitit writes the sbatch scripts and the jobs' logs to <sweep dir>/.submitit/<job id>/.
defaults:
  - submitit_slurm       # the plugin's own config; the keys below override it

partition: null          # sbatch --partition; required on most clusters (set on the command line)
timeout_min: 30          # wall-clock limit of each job, in minutes (a fig6 job takes seconds)
cpus_per_task: ${n_jobs} # one core per joblib worker of the job's tasks (n_jobs must be >= 1)
mem_gb: 4                # memory per job, in GB
array_parallelism: 16    # at most this many jobs of the array run at once
nodes: 1
tasks_per_node: 1        # one Hydra job per SLURM task; the parallelism inside is joblib's
max_num_timeout: 0       # no automatic resubmission: a rerun resumes from the task cache instead
