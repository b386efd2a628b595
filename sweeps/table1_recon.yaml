# Table 1 of the paper (§5.2): one reconstruction per shape, several shapes of each category, as one multirun
# at the paper's settings (exp recon_hand: 10k steps, Adam 1e-3 ×0.6 / 2000, 4000 + 4000 points per step):
#   python src/train.py -m --config-dir sweeps --config-name table1_recon
# 12 jobs of about 4 min each on an RTX 3090 (the paper's figure); on 2 CPU cores 10k steps take many hours
# each, so the CPU version shortens the schedule and the samples (state it when reporting its numbers):
#   python src/train.py -m --config-dir sweeps --config-name table1_recon \
#       trainer.max_steps=600 scheduler.step_size=200 data.points_per_step=1000 data.surface_points_per_step=1000 \
#       mesh.resolution=96 eval.samples=20000 callbacks.surface.every_n_steps=0 num_threads=1 logger=csv
# With the CPU fast preset instead (a documented departure: the multiresolution grid instead of the RFF
# network, 1000 + 1000 points, warm-up + cosine over 15k steps):
#   python src/train.py -m --config-dir sweeps --config-name table1_recon exp=recon_hand_fast task_name=recon_table1_fast
# or for a time per shape: add budget.train_seconds=300 trainer.max_steps=-1 num_threads=2 (as docs/results.md
# § Table 1 ran it, one run at a time).
# Then the table per run and per category (mean ± std [min, max]):
#   python src/collect_results.py multirun/recon_table1/<time> --group-by data.category --pictures \
#       --metrics chamfer_target_to_recon,chamfer_recon_to_target,chamfer_symmetric,normal_consistency,fscore@0.01,boundary_error
defaults:
  - train
  - override /exp: recon_hand
  - _self_
task_name: recon_table1
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      data.category: hands,heads,feet,torsos
      data.index: 0,1,2
