# The paper's hopf (§5.1), 100 vertices per loop at t = 2πk/100.
name: hopf
n: 100
