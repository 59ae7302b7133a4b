# rockcd: the brittle limit of the paper's bond law (docs/paper_study.md, "The brittle limit"):
# the default case (eta = 1, theta = 0, 400 reference cells) with the debonding distance delta_c
# taken from the paper's 10 mm down to 0.1 mm at the same C_n = C_t (the energy to break a bond,
# C delta_c s, falls with it), under both loadings, each at the default tol and ten times tighter.
# The velocity test's platen speed falls with delta_c (0.04 m/s at 10 mm), so that it stays
# quasi-static: the same travel per step against delta_c (the force ramp needs no such scaling).
#   rockcd sweep configs/brittle_limit.yaml --n-jobs 2

grid:
  zip:
    material.delta_c: [0.01, 0.003, 0.001, 0.0003, 0.0001]
    loading.velocity: [0.04, 0.012, 0.004, 0.0012, 0.0004]
  product:
    loading.mode: [force, velocity]
    solver.tol: [1.5e-5, 1.5e-6]

execution:
  name: brittle_limit
  n_jobs: -1
  backend: joblib
