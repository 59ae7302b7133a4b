# rockcd: a tiny study for the test suite (sweep, resume, report end to end).
# 2 x 2 = 4 cases of at most 40 cells. Not meant to give meaningful numbers.

sample:
  n_cells: 40

output:
  progress: false

grid:
  product:
    sample.eta: [1, 2]
    loading.theta: [0, 90]
  replicates: 1

execution:
  name: ci
