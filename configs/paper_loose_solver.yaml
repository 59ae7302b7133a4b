# rockcd: the paper's loading (force ramp) with NSGS run loose (docs/paper_study.md, "A loose
# solver"): does an unconverged solve
# give the paper's eta = 1 strength near C_n, and does it keep the rise at theta = 90 deg?
# eta = 1, 3, 6 x theta = 0, 30, 90 deg, 400 cells, seed 1, at three (tol, sweep cap) settings:
# the default (1.5e-5, 5000), (1e-4, 1000) and (1e-3, 300). The loose ones earn the flags
# loose_tolerance and few_sweeps: the point of the study is what those settings report.
#   rockcd sweep configs/paper_loose_solver.yaml --n-jobs 2      (21 s on 2 cores here)

loading:
  mode: force
  energies: false

grid:
  product:
    sample.eta: [1, 3, 6]
    loading.theta: [0, 30, 90]
  zip:
    solver.tol: [1.5e-5, 1.0e-4, 1.0e-3]
    solver.max_sweeps: [5000, 1000, 300]
  replicates: 1

execution:
  name: paper_loose_solver
  n_jobs: -1
  backend: joblib
