# @package _global_
# §5.4 ablations, applicable on top of any reconstruction or shape-space experiment (ablation=NAME):
# full = the published model, nothing removed.
