# rockcd: the paper's grid under the force ramp in the brittle limit of its bond law: delta_c =
# 0.1 mm instead of 10 mm at the same C_n = C_t, where the default case's strengths no longer move
# with delta_c (configs/brittle_limit.yaml; docs/paper_study.md, "The brittle limit"), solved ten times
# tighter than the default, where they no longer move with the tolerance either. The energy to
# break a bond, C delta_c s, is 1 % of the paper's: E_c/(2 gamma d) is read against gamma = 50 J/m^2.
#   rockcd sweep configs/paper_force_brittle.yaml --n-jobs 2
#   rockcd report results/paper_force_brittle

material:
  delta_c: 0.0001

solver:
  tol: 1.5e-6            # ten times the default: at delta_c = 0.1 mm the default tol moves sigma_y by 3.6 %

loading:
  mode: force

grid:
  product:
    sample.eta: [1, 2, 3, 4, 5, 6]
    loading.theta: [0, 15, 30, 45, 60, 70, 75, 80, 85, 90]
  replicates: 1

execution:
  name: paper_force_brittle
  n_jobs: -1
  backend: joblib
