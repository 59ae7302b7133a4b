# rockcd: the paper's study (configs/paper.yaml) with Mohr-Coulomb friction on intact
# bonds (material.mohr_coulomb: true, docs/model.md section 2): an intact bond in
# compression resists shear by C_t s + mu times its compression, not by C_t s alone.
# 60 cases; docs/paper_study.md, "The bond law", compares the verdicts.
#   rockcd sweep configs/paper_mohr_coulomb.yaml
#   rockcd report results/paper_mohr_coulomb

material:
  mohr_coulomb: true

grid:
  product:
    sample.eta: [1, 2, 3, 4, 5, 6]
    loading.theta: [0, 15, 30, 45, 60, 70, 75, 80, 85, 90]
  replicates: 1

execution:
  name: paper_mohr_coulomb
  n_jobs: -1
  backend: joblib
