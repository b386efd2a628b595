# The one training config of every application. Pick parts by group, e.g.
#   python src/train.py boundary=trefoil trainer.max_steps=2000
#   python src/train.py exp=minimal_trefoil           (a published experiment: conf/exp/*.yaml; exp= works too)
#   python src/train.py exp=recon_hand ablation=no_rff debug=tiny
defaults:
  - run_settings            # the run's own keys, budget: and mesh: (deepcurrents/config/run.py, mesh.py)
  - paths: default
  - model: paper            # f_θ: random Fourier features + MLP (§4.4)
  - boundary: circle        # Γ: a named curve or a polyline file
  - data: minimal           # samplers feeding the objective
  - objective: minimal      # loss terms (current loss, later metric / surface loss)
  # eval: the chosen data option's evaluation settings (deepcurrents/config/evaluation.py; none for minimal, planar)
  - optional eval: ${data}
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
