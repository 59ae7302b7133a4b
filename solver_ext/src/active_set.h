// active_set.h: the step's contact problem solved on the global (velocity)
// form by a semismooth Newton / primal–dual active-set method (internal).
//
// See the derivation at the top of active_set.cpp and docs/solver.md.
#ifndef ROCKCD_ACTIVE_SET_H
#define ROCKCD_ACTIVE_SET_H

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <cstdint>
#include <memory>
#include <vector>

#include "rows.h"

namespace rcd {

// The velocity unknowns of one body: 3 (free), 1 (force-driven platen, along
// dir) or 0 (fixed, velocity-driven).
struct BodyDofs {
    int first = 0, n = 0;
    Vec2 dir{0.0, 0.0};
    double mass = 0.0, inertia = 0.0;
};

struct ActiveSetResult {
    int iterations = 0;   // Newton iterations (linear solves)
    int factorizations = 0;
    bool converged = false;
    double residual = 0.0;  // max |force balance residual| / h over the dofs [N/m]
    double violation = 0.0; // max natural-map residual of the rows' laws [N s/m]
};

class ActiveSetSolver {
public:
    // Solve the step's problem. contacts: the rows (law, targets, Jacobians,
    // warm-start impulses rn, rt); free_state: v_free; state: in, the
    // warm-started velocities (the Newton start), out, v+ = v_free + M^-1 H r
    // of the impulses found (written only on success). On success the rows'
    // rn, rt, status hold the result; otherwise rows and state are untouched.
    // compliance: kappa, the relative compliance of equality rows; max_iter:
    // cap on Newton iterations.
    ActiveSetResult solve(std::vector<Contact>& contacts, const std::vector<BodyDofs>& dofs, int n_dofs,
                          const std::vector<BodyState>& free_state, std::vector<BodyState>& state, double h,
                          double compliance, int max_iter);

private:
    using SpMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
    struct Row {
        int nd;            // entries of g (<= 6)
        int dof[6];
        double g[6];
        double u0;         // velocity at v_free
        double b;          // target
        double eps;        // compliance
        double rho;        // 1 / the row's Delassus diagonal: the primal-dual test's scale
        double lo, hi;     // impulse bounds
    };
    std::vector<Row> rows_;
    std::vector<double> z_, r_;
    std::vector<int8_t> set_;
    std::vector<Eigen::Triplet<double>> trip_;
    std::vector<int> pattern_outer_, pattern_inner_;
    SpMat K_;
    // held by pointer: Eigen's factorizations cannot be moved, the world can
    std::unique_ptr<Eigen::SimplicialLDLT<SpMat, Eigen::Lower>> ldlt_;
    bool analyzed_ = false;

    bool factor(int n_dofs, const std::vector<double>& mass);
};

}  // namespace rcd

#endif  // ROCKCD_ACTIVE_SET_H
