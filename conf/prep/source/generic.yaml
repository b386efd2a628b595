# Any folder of meshes sharing one topology (same faces, in the same order) plus one label per face:
#   python -m data_prep source=generic source.root=/my/data source.categories='{hands: [2]}'
name: generic
root: ???                 # the folder
mesh_glob: "*.ply"        # mesh files inside it (.ply, .obj, .off, .stl), sorted by name; the first is the reference
labels_file: labels.txt   # per-face labels, whitespace separated (relative paths are inside root)
categories: ???           # category -> list of labels forming the part
components: {}            # category -> component index (0: largest on the first mesh; ties by centroid x)
up: [0.0, 0.0, 1.0]       # world up, for the contact sheet camera
max_meshes: null
