# Data stage: `python -m data_prep` from the repository root (what `make prep` runs).
# Pick the source with `source=anny` (default, from PyPI), `source=faust source.root=/path/to/sig17`
# or `source=generic source.root=... source.categories='{part: [label]}'`.
defaults:
  - source: anny
  - override hydra/job_logging: stdout  # log to the console only: no log files in the working directory
  - _self_

out_dir: data/prepared      # each category goes to <out_dir>/<category>/ (data/ is gitignored)
categories: null            # null: every category the source defines; or a subset, e.g. [hands, heads]
force: false                # true: re-prepare even when a category's manifest has the same config hash
laplacian: cotangent        # harmonic weights: cotangent (igl.cotmatrix) or intrinsic_delaunay (weights in [0, 1])
contact_sheet_meshes: 16    # meshes drawn in each category's contact_sheet.png (first ones, in file order)
progress: true              # tqdm progress bars
seam_tables: false          # true: also write <out_dir>/seams/<mesh>.json, the seam table of each body (conf/prep/body.yaml)

hydra:
  run:
    dir: .                  # do not create an outputs/ folder per run
  output_subdir: null       # do not write .hydra/ config copies
  job:
    chdir: false
