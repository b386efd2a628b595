# Linear warm-up, then a half cosine from lr down to final_fraction × lr at the last step (not the paper's).
_target_: deepcurrents.schedules.warmup_cosine
_partial_: true
total_steps: ${trainer.max_steps}
warmup_steps: 200
final_fraction: 0.01
