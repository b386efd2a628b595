name: optuna
best_params:
  model.encoding.sigma: 2.53069427200872
  model.encoding.num_frequencies: 1024
  model.width: 256
  model.hidden_layers: 4
  optimizer.lr: 0.0013007243855488718
best_value: 0.009829717214622054
