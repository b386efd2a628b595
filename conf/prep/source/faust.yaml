# FAUST as distributed with the SIG17 human-segmentation benchmark (Maron et al. 2017), which cannot be
# redistributed here: download it yourself and run
#   python -m data_prep source=faust source.root=/path/to/sig17_seg_benchmark
name: faust
root: ???                                     # folder holding meshes/ and segs/
mesh_glob: meshes/train/faust/*.ply           # the 100 registered FAUST meshes (shared topology)
labels_file: segs/train/faust/faust_corrected.txt  # one label per face
categories:                                   # category -> labels (as in the paper's code)
  heads: [1]
  hands: [2]
  forearms: [3]
  arms: [4]
  torsos: [5]
  feet: [8]
components: {}       # category -> component index (0: largest on the first mesh; ties by centroid x)
up: [0.0, 1.0, 0.0]  # FAUST is y-up (only used for the contact sheet camera)
max_meshes: null     # null: all files; an integer: the first ones (quick looks)
