# The one training config of every application. Pick parts by group, e.g.
#   python src/train.py boundary=trefoil trainer.max_steps=2000
#   python src/train.py exp=minimal_trefoil           (a published experiment: conf/exp/*.yaml; exp= works too)
#   python src/train.py exp=recon_hand ablation=no_rff debug=tiny
defaults:
  - paths: default
  - model: paper            # f_θ: random Fourier features + MLP (§4.4)
  - boundary: circle        # Γ: a named curve or a polyline file
  - data: minimal           # samplers feeding the objective
  - objective: minimal      # loss terms (current loss, later metric / surface loss)
  - optimizer: adam
  - scheduler: step
  - trainer: default
  - logger: wandb           # offline by default; logger=csv for plain CSV files
  - callbacks: default
  - hydra: default
  - _self_
  # Selected on the command line and applied in this order over everything above (Lightning-Hydra-Template's
  # shape: null by default, so `exp=hands` works; `exp=hands` is rewritten to it by deepcurrents.cli).
  - exp: null               # a published experiment or preset (conf/exp)
  - ablation: null          # one §5.4 removal (conf/ablation)
  - debug: null             # debug=tiny: a few steps of a tiny network, for tests and smoke runs (conf/debug)
  # debug=tiny's sample counts for the chosen data group (conf/debug/data/tiny_<data>.yaml); absent otherwise.
  - optional debug/data@_global_: ${debug}_${data}
  # and for the chosen encoding (conf/debug/encoding/tiny_<encoding>.yaml: the RFF's 16 features).
  - optional debug/encoding@_global_: ${debug}_${model/encoding}

task_name: train            # names the output folder outputs/<task_name>/<time>
seed: 0                     # seeds torch, numpy, python and the sample stream
ckpt_path: null             # resume from this Lightning checkpoint
resume: false               # true: resume from <output_dir>/checkpoints/last.ckpt if it exists
resume_anyway: false        # true: resume a checkpoint whose boundary, target or network differ (logged)
init_from: null             # a warm start: this checkpoint's network weights, then a fresh optimizer, schedule and step 0
optimized_metric: null      # a key of metrics.json returned to a sweeper (e.g. mean_distance, chamfer_target_to_recon)
matmul_precision: highest   # torch.set_float32_matmul_precision: highest | high (TF32) | medium
loss_weights: {}            # weight per loss term name (default 1)
num_threads: null           # torch intra-op threads (null: torch's default, all cores)

budget:                     # time-to-quality (python -m deepcurrents.benchmark.time_to_quality)
  train_seconds: null       # stop after this many seconds of training, evaluations excluded (null: max_steps)
  eval_at_seconds: []       # mesh and score the surface at these training times → quality_curve.json

mesh:
  resolution: 128           # marching-cubes grid per axis over the domain
  prune_delta: 5.0e-3       # δ: drop vertices with |ω| < δ (paper §5.2)
  prune_relative: 0.0       # ρ: also drop each piece of the level set whose median |ω| < ρ × the whole's (recon; 0: δ alone)
  trim_outside_boundary: true  # also drop the level set's rim outside Γ (off = the paper's rule only)
  mass_samples: 262144      # Sobol samples for the mass-derived area (0 skips it)
  adaptive: false           # true: full resolution only near the level set (256³ for the cost of ~128³ dense)
  level: boundary           # the level s = mean f over Γ (paper); surface: over the target's area samples (a departure)
