# rockcd: the resolution study's tolerance check (docs/paper_study.md, "At resolution"): seed 1 of
# the 1,600-cell points of configs/resolution_1600_force.yaml and _velocity.yaml, eta = 1, 3, 6 x
# theta = 0, 90 deg, at half the solver's tolerance. The same cases at the default tolerance are in
# those two studies: the difference is the error the stopping rule leaves at 1,600 cells.
#   rockcd sweep configs/resolution_tol_check.yaml --n-jobs 2

sample:
  n_cells: 1600

loading:
  energies: false

solver:
  tol: 7.5e-6            # half the default 1.5e-5 (the size-aware rule tightens both alike)

grid:
  product:
    loading.mode: [force, velocity]
    sample.eta: [1, 3, 6]
    loading.theta: [0, 90]
  replicates: 1

execution:
  name: resolution_tol_check
  n_jobs: -1
  backend: joblib
