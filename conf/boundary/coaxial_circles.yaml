# Two oppositely oriented circles at z = ±half_height; the minimal surface is a catenoid.
name: coaxial_circles
n: 100
radius: 0.5
half_height: 0.25
