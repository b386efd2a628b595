# The paper's borromean (§5.1), 100 vertices per loop at t = 2πk/100.
name: borromean
n: 100
