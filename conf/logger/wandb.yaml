# Offline by default (no network needed): upload later with `wandb sync <output_dir>/wandb/offline-run-*`.
wandb:
  _target_: pytorch_lightning.loggers.WandbLogger
  project: deepcurrents
  name: ${task_name}
  group: ${run_group:${task_name}}   # the task, and the sweep folder in a multirun
  save_dir: ${paths.output_dir}
  offline: true
  log_model: false
