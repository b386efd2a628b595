# Closed loops from a file: .txt rows "x y z" (blank line between loops) or .npy (V,3) / (L,V,3).
# Each loop repeats its first vertex at the end, or set close_loops: true.
name: file
path: ???
close_loops: false
