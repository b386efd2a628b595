# @package _global_
# debug=tiny with the RFF encoding (selected by train.yaml's defaults list): 16 features instead of 2048.
model:
  encoding:
    num_frequencies: 16
