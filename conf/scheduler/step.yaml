# lr × gamma every step_size optimiser steps (paper §5.1: ×0.6 every 10k).
_target_: torch.optim.lr_scheduler.StepLR
_partial_: true
step_size: 10000
gamma: 0.6
