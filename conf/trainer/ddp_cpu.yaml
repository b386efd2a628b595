# DDP simulated on CPU: 2 spawned processes talking over gloo (tests and laptops; spawn is the reliable
# start method under Hydra).
defaults:
  - cpu
  - _self_
strategy: ddp_spawn
devices: 2
