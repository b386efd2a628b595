root_dir: ${oc.env:DEEPCURRENTS_ROOT,.}   # repository root (override when running elsewhere)
data_dir: ${paths.root_dir}/data          # prepared datasets (make prep)
output_dir: ${hydra:runtime.output_dir}   # this run's folder (set by Hydra)
