# Default source: seeded random Anny bodies (pip package `anny`, Apache-2.0, offline, CPU).
# Every category is cut out of the same bodies, like FAUST's 10 subjects x 10 poses.
name: anny
categories: [hands, heads, feet, torsos, arms, forearms]  # known: see data_prep/sources/anny_source.py
n_meshes: 100          # bodies sampled, i.e. meshes per category
seed: 0                # seeds phenotypes and poses
side: R                # which hand, foot, arm and forearm
seam_cut: quads        # bone-group borders (shoulders, elbows, hips, knees): on Anny's quads, or plane | across | mitre | across_elbows (data_prep/README.md)
pose_scale: 1.0        # multiplies every joint-angle limit (0: rest pose, identity variation only)
batch_size: 50         # bodies per Anny forward pass
phenotypes:            # uniform ranges; Anny's phenotypes live in [0, 1]
  gender: [0.0, 1.0]   # 0 male, 1 female
  age: [0.5, 1.0]      # Anny: 0 baby, 1/3 child, 2/3 young adult, 1 old; from 0.5 on: teenagers to old
  muscle: [0.0, 1.0]
  weight: [0.0, 1.0]
  height: [0.0, 1.0]
  proportions: [0.0, 1.0]
