# rockcd: the study of the paper (Cantor, Ovalle, Azema, Powders & Grains 2021):
# eta = 1..6 x theta = 0..90 deg, one sample per point: 60 cases.
# The base case is the default case (docs/model.md defaults, see configs/default.yaml
# and docs/config.md); only the grid is given here.
#   rockcd sweep configs/paper.yaml [--dry-run] [--set execution.n_jobs=2]
#   rockcd report results/paper

grid:
  product:
    sample.eta: [1, 2, 3, 4, 5, 6]
    loading.theta: [0, 15, 30, 45, 60, 70, 75, 80, 85, 90]
  replicates: 1        # seeds sample.seed + 0 .. n-1; raise it for error bars

execution:
  name: paper          # results go to results/paper
  n_jobs: -1           # all cores
  backend: joblib
