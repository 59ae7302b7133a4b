// local_nsgs.cpp: nonsmooth Gauss–Seidel on an assembled Delassus matrix.
//
// rcd_solve_local_problem solves  u = W r + q  with every contact's law
// (A, T0, mu_T, b), W given in CSR, by the NSGS driver of a run (nsgs.h) on
// a row source whose other rows act through W r instead of the bodies'
// velocities: contact c's velocity is  u_c = (W r + q)_c  (two sparse row
// products), and the driver solves the 2x2 law exactly (the same
// solve_local, local_law.h), with the same 1e-12 relative shift of W_cc's
// diagonal as a run's rows, the same Quad norm and the same momentum rule.
// With momentum, each sweep after the second may start from
// r = (1 + beta) G - beta G_prev, the last two sweeps' outputs, extrapolated
// in a pass over r before the sweep (u follows from r by the row products),
// where a run extrapolates the bodies' velocities the same way (equal by
// linearity). The cost of a sweep is O(nnz(W)) instead of O(contacts); it
// exists to solve problems read from FCLIB files (and to check the export),
// not for speed.
#include "rockcd_solver.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "c_edge.h"
#include "nsgs.h"

namespace rcd {
namespace {

// What solve_local reads (see local_law.h): W_cc (wnn, wnt | wnt, wtt adjacent), the law, the targets.
struct LocalRow {
    double wnn, wnt, wtt, idet;
    double A, T0, muT;
    double bn, bt;
    int status;
};


std::string at(const char* what, long i) { return std::string(what) + "[" + std::to_string(i) + "]"; }

// (W r)_i for one CSR row
inline double row_dot(const int32_t* row_ptr, const int32_t* col_idx, const double* values, const double* r,
                      int i) {
    double s = 0.0;
    for (int32_t k = row_ptr[i]; k < row_ptr[i + 1]; ++k) s += values[k] * r[col_idx[k]];
    return s;
}

// The assembled problem's row source for the NSGS driver: the other rows seen through W r + q.
// Momentum extrapolates every impulse in a pass before the sweep (u follows from r).
struct LocalRows {
    static constexpr bool kFusedRows = false;
    LocalRow* rows;
    int n;
    const int32_t *row_ptr, *col_idx;
    const double *values, *q;
    double* r;      // [2n] the impulses
    double* prev;   // [2n] momentum: the last sweep's output

    int size() const { return n; }
    LocalRow& row(int k) const { return rows[k]; }
    double* impulse(int k) const { return r + 2 * k; }
    D2 velocity(int k, const LocalRow&) const {
        return make2(row_dot(row_ptr, col_idx, values, r, 2 * k) + q[2 * k],
                     row_dot(row_ptr, col_idx, values, r, 2 * k + 1) + q[2 * k + 1]);
    }
    void apply(int, const LocalRow&, D2) const {}  // W r reads the new impulse itself
    void extrapolate(double beta) const {
        const double a = 1.0 + beta;
        for (int i = 0; i < 2 * n; ++i) extrapolate_in_place(r[i], prev[i], a, beta);
    }
};

void solve(int32_t nc, const int32_t* row_ptr, const int32_t* col_idx, const double* values, const double* q,
           const double* law, const double* target, const double* mu, const rcd_local_settings& cfg, double* r,
           double* u, rcd_local_stats* stats) {
    check(nc >= 0 && nc <= (INT32_MAX - 1) / 2, "n_contacts must be in [0, 2^30)");
    const NsgsSettings settings{cfg.tol, cfg.max_sweeps, cfg.min_sweeps, cfg.acceleration};
    check_nsgs_settings(settings);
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
        L.status = 0;
    }
    // the sweeps: a run's NSGS driver
    std::vector<double> prev(cfg.acceleration == RCD_ACCEL_MOMENTUM ? static_cast<size_t>(m) : 0);
    LocalRows src{rows.data(), nc, row_ptr, col_idx, values, q, r, prev.data()};
    const NsgsResult res = nsgs(src, settings);
    if (!res.finite) throw NumericalFailure("non-finite impulse at sweep " + std::to_string(res.sweeps));
    if (u)
        for (int i = 0; i < m; ++i) u[i] = row_dot(row_ptr, col_idx, values, r, i) + q[i];
    if (stats) {
        stats->sweeps = res.sweeps;
        stats->converged = res.converged ? 1 : 0;
        stats->error = res.error;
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
