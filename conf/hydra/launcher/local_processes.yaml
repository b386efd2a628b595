# submitit's local executor: each job of a sweep in its own process on this machine, through the same code
# path as hydra/launcher=slurm (for trying a cluster sweep before submitting it; the tests use it).
defaults:
  - submitit_local
timeout_min: 60
gpus_per_node: 0
cpus_per_task: 1
