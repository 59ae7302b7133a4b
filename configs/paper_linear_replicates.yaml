# rockcd: the replicate study (configs/paper_replicates.yaml: 5 sample seeds a point,
# 300 cases) under the linear softening law (material.softening: linear, docs/model.md
# section 2); docs/paper_study.md, "The bond law", compares its verdicts with the
# rectangular law's.
#   rockcd sweep configs/paper_linear_replicates.yaml [--n-jobs 2]
#   rockcd report results/paper_linear_replicates

material:
  softening: linear

grid:
  product:
    sample.eta: [1, 2, 3, 4, 5, 6]
    loading.theta: [0, 15, 30, 45, 60, 70, 75, 80, 85, 90]
  replicates: 5

execution:
  name: paper_linear_replicates
  n_jobs: -1
  backend: joblib
