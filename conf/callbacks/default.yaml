checkpoint:
  _target_: pytorch_lightning.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  save_last: true
  every_n_train_steps: 1000
  save_top_k: 0
progress_bar:              # a tqdm bar over steps (dropped when trainer.enable_progress_bar=false)
  _target_: deepcurrents.callbacks.StepProgressBar
  refresh_rate: 10
lr_monitor:
  _target_: pytorch_lightning.callbacks.LearningRateMonitor
  logging_interval: step
surface:
  _target_: deepcurrents.callbacks.SurfaceExport
  out_dir: ${paths.output_dir}
  mesh: ${mesh}              # every meshing setting of the run, as src/evaluate.py reads them
  evaluation: ${oc.select:eval,null}  # the application's eval: settings (none for minimal and planar runs)
  every_n_steps: 0          # > 0: also mesh every n steps
clock:                     # training wall-clock (evaluation excluded), an optional time budget and quality curve
  _target_: deepcurrents.callbacks.TrainingClock
  out_dir: ${paths.output_dir}
  train_seconds: ${budget.train_seconds}
  eval_at_seconds: ${budget.eval_at_seconds}
  mesh: ${mesh}              # every meshing setting of the run, as src/evaluate.py reads them
  evaluation: ${oc.select:eval,null}
