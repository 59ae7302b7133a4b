# rockcd: the paper's procedure at resolution (docs/paper_study.md, "At resolution"), one of the
# configs configs/resolution_*.yaml that split the study so each part finishes in under an hour on
# 2 cores and resumes where it stopped: eta = 1, 3, 6 x theta = 0, 30, 90 deg at the bounded-error
# solver default, a strength study (loading.energies false: sigma_y, sigma_c, Z*; findings 1-3).
# This part: 400 reference cells, d = 2 m (rates scaled with d), force ramp (the paper's loading), 5 seeds a point:
# the middle of the series at fixed cell size (d = 1, 2, 4 m at 100, 400, 1,600 cells).
#   rockcd sweep configs/resolution_d2_force.yaml --n-jobs 2

sample:
  n_cells: 400
  diameter: 2.0

loading:
  mode: force
  energies: false
  velocity: 0.08           # the rates scaled with d: the same strain rate
  force_rate: 40000

grid:
  product:
    sample.eta: [1, 3, 6]
    loading.theta: [0, 30, 90]
  replicates: 5        # seeds sample.seed + 0 .. 4

execution:
  name: resolution_d2_force
  n_jobs: -1
  backend: joblib
