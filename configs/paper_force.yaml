# rockcd: the paper's grid (configs/paper.yaml: eta = 1..6 x theta = 0..90 deg, one sample a point)
# under the paper's own loading, the force ramp, with the paper's bond (delta_c = 10 mm): the
# reference for configs/paper_force_brittle.yaml (docs/paper_study.md, "The brittle limit").
#   rockcd sweep configs/paper_force.yaml --n-jobs 2
#   rockcd report results/paper_force

loading:
  mode: force

grid:
  product:
    sample.eta: [1, 2, 3, 4, 5, 6]
    loading.theta: [0, 15, 30, 45, 60, 70, 75, 80, 85, 90]
  replicates: 1

execution:
  name: paper_force
  n_jobs: -1
  backend: joblib
