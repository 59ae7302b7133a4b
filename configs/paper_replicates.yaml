# rockcd: the study of the paper with replicates: eta = 1..6 x theta = 0..90 deg x 5 sample
# seeds (sample.seed 1..5): 300 cases, for the mean and 95 % interval of each point and a
# Weibull fit of both strengths per (eta, theta) (docs/sweeps.md, "Verdicts on both
# strengths, and replicates"). Seed 1 is the sample of configs/paper.yaml.
#   rockcd sweep configs/paper_replicates.yaml [--n-jobs 2]
#   rockcd report results/paper_replicates
# A reduced set (the cases are the same, so the full run reuses them):
#   rockcd sweep configs/paper_replicates.yaml --set 'grid.product.loading.theta=[0,30,60,90]'

grid:
  product:
    sample.eta: [1, 2, 3, 4, 5, 6]
    loading.theta: [0, 15, 30, 45, 60, 70, 75, 80, 85, 90]
  replicates: 5        # seeds sample.seed + 0 .. 4

execution:
  name: paper_replicates   # results go to results/paper_replicates
  n_jobs: -1
  backend: joblib
