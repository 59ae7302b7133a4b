# rockcd: the paper's procedure at resolution (docs/paper_study.md, "At resolution"), one of the
# configs configs/resolution_*.yaml that split the study so each part finishes in under an hour on
# 2 cores and resumes where it stopped: eta = 1, 3, 6 x theta = 0, 30, 90 deg at the bounded-error
# solver default, a strength study (loading.energies false: sigma_y, sigma_c, Z*; findings 1-3).
# This part: 1,600 reference cells, d = 4 m (rates scaled with d), force ramp (the paper's loading), 5 seeds a point.
#   rockcd sweep configs/resolution_d4_force.yaml --n-jobs 2
#   (the size-effect fit over these studies: docs/paper_study.md, "At resolution")

sample:
  n_cells: 1600
  diameter: 4.0

loading:
  mode: force
  energies: false
  velocity: 0.16           # the rates scaled with d: the same strain rate
  force_rate: 80000

grid:
  product:
    sample.eta: [1, 3, 6]
    loading.theta: [0, 30, 90]
  replicates: 5        # seeds sample.seed + 0 .. 4

execution:
  name: resolution_d4_force
  n_jobs: -1
  backend: joblib
