# rockcd: the disc size the paper does not give. d = 0.25 .. 4 m at the paper's C_n = C_t =
# 10 kPa, gamma = 50 J/m^2 (so delta_c = 2 gamma / C_n = 10 mm for every d) and the default
# 400 reference cells: delta_c / d runs from 4 % to 0.25 %, delta_c over the cell size from
# 0.9 to 0.06. Two samples: the default case (eta = 1, theta = 0) and eta = 3, theta = 30.
#   rockcd sweep configs/disc_size.yaml --n-jobs 2
#   python benchmarks/disc_size.py results/disc_size     # the table and docs/figures/disc_size.png

grid:
  product:
    sample.diameter: [0.25, 0.5, 1.0, 2.0, 4.0]
  zip:
    sample.eta: [1, 3]
    loading.theta: [0, 30]
  replicates: 1

execution:
  name: disc_size
  n_jobs: 2
  backend: joblib
