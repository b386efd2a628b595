# @package _global_
# Figure 1, right: the same boundary under the data-dependent metric of the upper semicircle over [a, b]
# (B_x = I − n nᵀ, eq. 22 in 2-D): the current moves onto the semicircle.
defaults:
  - planar_segment
  - _self_
task_name: planar_semicircle
objective:
  metric:
    _target_: deepcurrents.riemannian_metric.SemicircleMetric
    center: [0.0, 0.0]
    radius: 0.4
