// local_nsgs.cpp: nonsmooth Gauss–Seidel on an assembled Delassus matrix.
//
// rcd_solve_local_problem solves  u = W r + q  with every contact's law
// (A, T0, mu_T, b), W given in CSR. It is the body-based sweep of solver.cpp
// with the body velocities replaced by W: contact c's velocity without its
// own impulse is  q_c = (W r + q)_c - W_cc r_c  (two sparse row products),
// the 2x2 problem is solved exactly by the same solve_local (local_law.h),
// with the same 1e-12 relative shift of W_cc's diagonal and the same Quad norm
// sqrt(sum_c dr_c.W_cc dr_c / sum_c r_c.W_cc r_c).
// With momentum (settings.acceleration), each sweep after the second may start
// from r = (1 + beta) G - beta G_prev, the last two sweeps' outputs, with the
// beta and restart rule of a run's momentum (Momentum, momentum.h): u is
// recomputed from r by the row products, where the body-based sweep
// extrapolates the bodies' velocities the same way (equal by linearity).
// The cost of a sweep is O(nnz(W)) instead of O(contacts); it exists to solve
// problems read from FCLIB files (and to check the export), not for speed.
#include "rockcd_solver.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "momentum.h"  // the run's momentum rule
#include "c_edge.h"
#include "local_law.h"

namespace rcd {
namespace {

// What solve_local reads (see local_law.h).
struct LocalRow {
    double wnn, wnt, wtt, idet;
    double A, T0, muT;
    double bn, bt;
};


std::string at(const char* what, long i) { return std::string(what) + "[" + std::to_string(i) + "]"; }

// (W r)_i for one CSR row
inline double row_dot(const int32_t* row_ptr, const int32_t* col_idx, const double* values, const double* r,
                      int i) {
    double s = 0.0;
    for (int32_t k = row_ptr[i]; k < row_ptr[i + 1]; ++k) s += values[k] * r[col_idx[k]];
    return s;
}

void solve(int32_t nc, const int32_t* row_ptr, const int32_t* col_idx, const double* values, const double* q,
           const double* law, const double* target, const double* mu, const rcd_local_settings& cfg, double* r,
           double* u, rcd_local_stats* stats) {
    check(nc >= 0 && nc <= (INT32_MAX - 1) / 2, "n_contacts must be in [0, 2^30)");
    check(std::isfinite(cfg.tol) && cfg.tol > 0.0, "settings.tol must be > 0");
    check(cfg.max_sweeps >= 1, "settings.max_sweeps must be >= 1");
    check(cfg.min_sweeps >= 1 && cfg.min_sweeps <= cfg.max_sweeps,
            "settings.min_sweeps must be in [1, max_sweeps]");
    check(cfg.acceleration == RCD_ACCEL_NONE || cfg.acceleration == RCD_ACCEL_MOMENTUM,
          "settings.acceleration must be 0 (none) or 1 (momentum), got " + std::to_string(cfg.acceleration));
    const int m = 2 * nc;
    if (nc > 0) {
        check(row_ptr && col_idx && values && q && r, "row_ptr, col_idx, values, q and r must not be NULL");
        check(law || mu, "either law or mu must be given");
        check(row_ptr[0] == 0, "row_ptr[0] must be 0");
        for (int i = 0; i < m; ++i)
            check(row_ptr[i + 1] >= row_ptr[i], at("row_ptr", i + 1) + " is smaller than the entry before it");
        const int32_t nnz = row_ptr[m];
        for (int32_t k = 0; k < nnz; ++k) {
            check(col_idx[k] >= 0 && col_idx[k] < m, at("col_idx", k) + " is outside [0, 2 n_contacts)");
            check(std::isfinite(values[k]), at("values", k) + " is not finite");
        }
        for (int i = 0; i < m; ++i) {
            check(std::isfinite(q[i]), at("q", i) + " is not finite");
            check(std::isfinite(r[i]), at("r", i) + " (starting impulse) is not finite");
        }
    }
    // the local rows: diagonal blocks of W (shifted as in fill_row) and laws
    std::vector<LocalRow> rows(static_cast<size_t>(nc));
    for (int c = 0; c < nc; ++c) {
        double b[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
        for (int d = 0; d < 2; ++d)
            for (int32_t k = row_ptr[2 * c + d]; k < row_ptr[2 * c + d + 1]; ++k) {
                const int j = col_idx[k] - 2 * c;
                if (j == 0 || j == 1) b[d][j] += values[k];
            }
        const double scale = std::fabs(b[0][0]) + std::fabs(b[1][1]);
        check(std::fabs(b[0][1] - b[1][0]) <= 1e-9 * scale,
                "W's diagonal block of contact " + std::to_string(c) + " is not symmetric");
        check(b[0][0] > 0.0 && b[1][1] > 0.0,
                "W's diagonal block of contact " + std::to_string(c) +
                    " is not positive definite (does the contact involve a movable body?)");
        LocalRow& L = rows[c];
        const double reg = 1e-12 * (b[0][0] + b[1][1]);
        L.wnn = b[0][0] + reg;
        L.wnt = 0.5 * (b[0][1] + b[1][0]);
        L.wtt = b[1][1] + reg;
        const double det = L.wnn * L.wtt - L.wnt * L.wnt;
        check(det > 0.0 && std::isfinite(det),
                "W's diagonal block of contact " + std::to_string(c) + " is singular");
        L.idet = 1.0 / det;
        if (law) {
            L.A = law[3 * c];
            L.T0 = law[3 * c + 1];
            L.muT = law[3 * c + 2];
        } else {
            L.A = 0.0;
            L.T0 = 0.0;
            L.muT = mu[c];
        }
        check(std::isfinite(L.A) && L.A >= 0.0, at("law", c) + ": A must be finite and >= 0");
        check(std::isfinite(L.T0) && L.T0 >= 0.0, at("law", c) + ": T0 must be finite and >= 0");
        check(std::isfinite(L.muT) && L.muT >= 0.0,
                (law ? at("law", c) + ": mu_T" : at("mu", c)) + " must be finite and >= 0");
        L.bn = target ? target[2 * c] : 0.0;
        L.bt = target ? target[2 * c + 1] : 0.0;
        check(std::isfinite(L.bn) && std::isfinite(L.bt), at("target", c) + " is not finite");
    }
    // the sweeps, as in World::nsgs (Gauss–Seidel, momentum)
    const bool momentum = cfg.acceleration == RCD_ACCEL_MOMENTUM;
    Momentum mom;
    mom.begin();
    std::vector<double> prev(momentum ? static_cast<size_t>(m) : 0);  // the last sweep's output
    double beta = 0.0;
    int sweep = 0;
    double err = 0.0;
    bool conv = nc == 0;
    while (!conv && sweep < cfg.max_sweeps) {
        if (momentum && sweep > 0) {  // every sweep after the first keeps its output, mixed if beta != 0
            // x = (1 + beta) G_k - beta G_{k-1}, element by element as World's momentum
            const double a = 1.0 + beta;
            for (int i = 0; i < m; ++i) {
                const double g = r[i];
                if (beta != 0.0) r[i] = a * g - beta * prev[i];
                prev[i] = g;
            }
        }
        double num = 0.0, den = 0.0;
        for (int c = 0; c < nc; ++c) {
            const LocalRow& L = rows[c];
            double& rn_c = r[2 * c];
            double& rt_c = r[2 * c + 1];
            const double un = row_dot(row_ptr, col_idx, values, r, 2 * c) + q[2 * c];
            const double ut = row_dot(row_ptr, col_idx, values, r, 2 * c + 1) + q[2 * c + 1];
            const double qn = un - L.wnn * rn_c - L.wnt * rt_c;
            const double qt = ut - L.wnt * rn_c - L.wtt * rt_c;
            double rn = rn_c, rt = rt_c;
            solve_local(L, qn, qt, rn, rt);
            const double drn = rn - rn_c, drt = rt - rt_c;
            rn_c += drn;
            rt_c += drt;
            num += drn * (L.wnn * drn + L.wnt * drt) + drt * (L.wnt * drn + L.wtt * drt);
            den += rn_c * (L.wnn * rn_c + L.wnt * rt_c) + rt_c * (L.wnt * rn_c + L.wtt * rt_c);
        }
        ++sweep;
        err = den > 0.0 ? std::sqrt(num / den) : (num > 0.0 ? INFINITY : 0.0);
        conv = sweep >= cfg.min_sweeps && err <= cfg.tol;
        if (!std::isfinite(num) || !std::isfinite(den))
            throw NumericalFailure("non-finite impulse at sweep " + std::to_string(sweep));
        if (momentum && !conv && sweep < cfg.max_sweeps) {  // World::nsgs's condition
            beta = mom.next(std::sqrt(num));
        }
    }
    if (u)
        for (int i = 0; i < m; ++i) u[i] = row_dot(row_ptr, col_idx, values, r, i) + q[i];
    if (stats) {
        stats->sweeps = sweep;
        stats->converged = conv ? 1 : 0;
        stats->error = err;
    }
}

}  // namespace
}  // namespace rcd

extern "C" {

RCD_API rcd_status rcd_solve_local_problem(int32_t n_contacts, const int32_t* row_ptr, const int32_t* col_idx,
                                           const double* values, const double* q, const double* law,
                                           const double* target, const double* mu,
                                           const rcd_local_settings* settings, double* r, double* u,
                                           rcd_local_stats* stats, char* err, size_t err_len) {
    return rcd::guarded(err, err_len, [&]() {
        rcd::check(settings != nullptr, "settings must not be NULL");
        rcd::solve(n_contacts, row_ptr, col_idx, values, q, law, target, mu, *settings, r, u, stats);
        return RCD_OK;
    });
}

}  // extern "C"
