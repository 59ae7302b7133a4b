# rockcd: the paper's procedure at resolution (docs/paper_study.md, "At resolution"), one of the
# configs configs/resolution_*.yaml that split the study so each part finishes in under an hour on
# 2 cores and resumes where it stopped: eta = 1, 3, 6 x theta = 0, 30, 90 deg at the bounded-error
# solver default, a strength study (loading.energies false: sigma_y, sigma_c, Z*; findings 1-3).
# This part: 3,200 reference cells, d = 1 m, force ramp (the paper's loading), 3 seeds a point.
#   rockcd sweep configs/resolution_3200_force.yaml --n-jobs 2
#   (the size-effect fit over these studies: docs/paper_study.md, "At resolution")

sample:
  n_cells: 3200

loading:
  mode: force
  energies: false

grid:
  product:
    sample.eta: [1, 3, 6]
    loading.theta: [0, 30, 90]
  replicates: 3        # seeds sample.seed + 0 .. 2

execution:
  name: resolution_3200_force
  n_jobs: -1
  backend: joblib
