# A SLURM cluster instead of the local cores: `... -m hydra/launcher=slurm [hydra.launcher.partition=<p>]`.
# Each sweep job becomes one SLURM array task (submitit); the pipeline code is unchanged.
# Fields: hydra_plugins.hydra_submitit_launcher.config.SlurmQueueConf.
defaults:
  - submitit_slurm
  - _self_

timeout_min: 30        # a job: one scenario run, one ROA grid or one Monte Carlo case
cpus_per_task: 2       # the batch engine splits a grid over roa.n_jobs processes
mem_gb: 4
tasks_per_node: 1
nodes: 1
partition: null        # your cluster's partition
array_parallelism: 64  # at most this many jobs at once
setup:                 # run before each job, e.g. activate the project's environment
  - "source .venv/bin/activate"
