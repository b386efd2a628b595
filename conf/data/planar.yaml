# Figure 1: the signed point pair δ_end − δ_start in the plane and uniform samples of U = [lo, hi]².
_target_: deepcurrents.data.planar.PlanarPairData
start: [-0.4, 0.0]           # |b − a| = 0.8: shorter than leaving U from both ends (0.6 + 0.6)
end: [0.4, 0.0]
points_per_step: 4096
domain: [-1.0, 1.0]
seed: ${seed}
