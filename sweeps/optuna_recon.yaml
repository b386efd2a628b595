# Hyperparameter search on one hand reconstruction with the Optuna sweeper (TPE): RFF σ and count, MLP width
# and depth, learning rate; it minimises `optimized_metric` (the symmetric Chamfer distance of the final
# surface, returned by src/train.py). A failed trial is recorded as failed and the search goes on.
#   python src/train.py --config-dir sweeps --config-name optuna_recon                 # 20 trials, paper length
#   python src/train.py --config-dir sweeps --config-name optuna_recon \
#       trainer.max_steps=300 scheduler.step_size=100 mesh.resolution=96 hydra.sweeper.n_trials=8   # CPU-sized
#   python src/collect_results.py multirun/optuna_recon/<time> --plot chamfer_symmetric --x model.encoding.sigma
# The best setting is written by the sweeper to multirun/optuna_recon/<time>/optimization_results.yaml.
# On a cluster add hydra/launcher=slurm (conf/hydra/launcher/slurm.yaml) and raise hydra.sweeper.n_jobs.
defaults:
  - train
  - override /exp: recon_hand
  - override hydra/sweeper: optuna
  - override hydra/sweeper/sampler: tpe
  - _self_
task_name: optuna_recon
optimized_metric: chamfer_symmetric
hydra:
  mode: MULTIRUN
  sweeper:
    direction: minimize
    study_name: ${task_name}
    n_trials: 20
    n_jobs: 1                 # trials per batch (the launcher may run a batch in parallel)
    max_failure_rate: 1.0     # a failed trial (bad setting, crash) does not stop the search
    sampler:
      seed: ${seed}
      n_startup_trials: 5     # random trials before TPE models the results
    params:
      model.encoding.sigma: interval(0.5, 8.0)
      model.encoding.num_frequencies: choice(256, 512, 1024)
      model.width: choice(128, 256, 512)
      model.hidden_layers: range(2, 6)   # 2..6: the Optuna sweeper makes range() an integer interval with its end
      optimizer.lr: tag(log, interval(1e-4, 3e-3))
