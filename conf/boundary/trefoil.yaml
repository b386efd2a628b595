# The paper's trefoil (§5.1), 100 vertices per loop at t = 2πk/100.
name: trefoil
n: 100
