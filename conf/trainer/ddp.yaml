# Data-parallel training with Lightning's DDP: one process per device, gradients all-reduced (the identity
# codes too: they are one dense embedding). Each process draws its own meshes and points (data/shape_space.py).
#   python src/train.py exp=hands trainer=ddp trainer.devices=4            (one node, 4 GPUs)
#   srun python src/train.py exp=hands trainer=ddp trainer.num_nodes=2     (2 nodes, launched by the cluster)
defaults:
  - default
  - _self_
strategy: ddp
devices: auto               # all visible devices of the node
num_nodes: 1
