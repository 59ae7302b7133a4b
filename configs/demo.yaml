# rockcd: a small study meant to show the paper's main result in a few minutes
# (docs/model.md section 6): the isotropic sample (eta = 1) should keep sigma_c near
# C_n for every theta; the layered one (eta = 3) should be weaker at diagonal
# theta and stronger near 90 deg.
# 2 x 4 = 8 cases of 150 cells (for eta = 1; fewer for eta = 3, as the total
# bond length is kept constant).
#   rockcd sweep configs/demo.yaml && rockcd report results/demo

sample:
  n_cells: 150

grid:
  product:
    sample.eta: [1, 3]
    loading.theta: [0, 30, 60, 90]
  replicates: 1

execution:
  name: demo
  n_jobs: -1
