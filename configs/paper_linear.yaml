# rockcd: the paper's study (configs/paper.yaml) under the linear softening law
# (material.softening: linear, docs/model.md section 2): a bond point's limits fall
# linearly to 0 at 2 delta_c, with the same energy 2 gamma to break as the paper's
# rectangular law. 60 cases; docs/paper_study.md, "The bond law", compares the verdicts.
#   rockcd sweep configs/paper_linear.yaml
#   rockcd report results/paper_linear

material:
  softening: linear

grid:
  product:
    sample.eta: [1, 2, 3, 4, 5, 6]
    loading.theta: [0, 15, 30, 45, 60, 70, 75, 80, 85, 90]
  replicates: 1

execution:
  name: paper_linear
  n_jobs: -1
  backend: joblib
