# Linear warm-up, then a half cosine from lr down to final_fraction × lr at the last step (not the paper's).
_target_: deepcurrents.schedules.warmup_cosine
_partial_: true
total_steps: ${trainer.max_steps}
warmup_steps: 200
final_fraction: 0.01
# Seconds of training (evaluations excluded) at which the decay also ends, whichever of this and total_steps
# comes first; e.g. ${budget.train_seconds} to fit the schedule to a time budget on any machine. null: steps only.
total_seconds: null
