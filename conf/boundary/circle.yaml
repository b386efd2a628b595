# A circle in the plane z = const (counter-clockwise from +z); its minimal surface is the flat disk.
name: circle
n: 100          # vertices
radius: 0.5
z: 0.0
