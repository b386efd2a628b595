# @package _global_
# §5.4: ReLU instead of softplus in the MLP.
model:
  activation: relu
