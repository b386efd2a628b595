# SLURM through submitit: the same sweep (or single run) on a cluster, one job per run, unchanged otherwise.
#   python src/train.py -m --config-dir sweeps --config-name ablation_recon hydra/launcher=slurm resume=true \
#       hydra.launcher.partition=gpu
# With resume=true a job that hits the time limit is requeued (max_num_timeout) and resumes from its own
# checkpoints/last.ckpt. Partition and account default to $SLURM_PARTITION and $SLURM_ACCOUNT.
# submitit writes each job's logs to <sweep dir>/.submitit/<job id>/.
defaults:
  - submitit_slurm
timeout_min: 1440           # per job; the paper's 1e5-step minimal surfaces take hours on one GPU
nodes: 1
tasks_per_node: 1
gpus_per_node: 1
cpus_per_task: 8            # DataLoader workers for the closest-point and augmentation work
mem_gb: 32
partition: ${oc.env:SLURM_PARTITION,null}
account: ${oc.env:SLURM_ACCOUNT,null}
max_num_timeout: 3          # requeues after a timeout or preemption
array_parallelism: 32       # jobs of one sweep running at once
