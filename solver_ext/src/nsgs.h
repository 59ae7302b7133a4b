// nsgs.h: the one nonsmooth Gauss–Seidel driver (internal): the sweep, the
// stopping test and the momentum, over any row source.
//
// Two row sources use it: the time step's hot rows, whose other rows act
// through the bodies' velocities (step_solve.cpp, BodyRows), and the rows of
// an assembled Delassus matrix, whose other rows act through W r
// (local_nsgs.cpp, rcd_solve_local_problem). So an FCLIB problem exported
// from a run and solved with the run's settings repeats the run's sweeps.
//
// One sweep visits the rows in order; for row k it takes the other rows'
// impulses as known through u = H_k^T v (q = u - W_kk r_k), solves the 2x2
// law exactly (local_law.h), applies the change, and sums the W_kk norms of
// the changes (num) and of the impulses (den). A step stops once the Quad
// norm err = sqrt(num / den) is at most tol after at least min_sweeps
// sweeps, or at max_sweeps, or at a sweep that is no longer finite.
//
// Momentum (settings.acceleration RCD_ACCEL_MOMENTUM): one sweep is a map
// G: r -> r' on all impulses, and the bodies' velocities v = v_free + M^-1 H r
// are affine in r, so an affine combination of iterates has the same
// combination of their velocities (exact by linearity). After a sweep the
// next one starts from x = G_k + beta_t (G_k - G_{k-1}), beta_t = (t - 1)/(t + 2),
// t the sweeps since the last restart (Nesterov's sequence; O'Donoghue and
// Candes 2015 for the restart): none in the first Momentum::kWarmup sweeps of
// a step (and after a restart), a restart when a sweep's change exceeds
// Momentum::kGrowth times its best since the last restart. A step always
// ends on a plain sweep's output (each row's exact local solve), so what is
// reported satisfies the local laws as with plain NSGS.
#ifndef ROCKCD_NSGS_H
#define ROCKCD_NSGS_H

#include <cmath>
#include <string>
#include <type_traits>

#include "c_edge.h"
#include "local_law.h"
#include "pair2.h"
#include "rockcd_solver.h"

namespace rcd {

struct NsgsSettings {
    double tol;        // on the Quad norm
    int max_sweeps;    // >= 1
    int min_sweeps;    // in [1, max_sweeps]
    int acceleration;  // rcd_acceleration
};

// The checks of the NSGS settings, shared by rcd_settings (validate_settings) and
// rcd_local_settings (rcd_solve_local_problem).
inline void check_nsgs_settings(const NsgsSettings& s) {
    check(std::isfinite(s.tol) && s.tol > 0.0, "settings.tol must be > 0");
    check(s.max_sweeps >= 1, "settings.max_sweeps must be >= 1");
    check(s.min_sweeps >= 1 && s.min_sweeps <= s.max_sweeps, "settings.min_sweeps must be in [1, max_sweeps]");
    check(s.acceleration == RCD_ACCEL_NONE || s.acceleration == RCD_ACCEL_MOMENTUM,
          "settings.acceleration must be 0 (none) or 1 (momentum), got " + std::to_string(s.acceleration));
}

struct NsgsResult {
    int sweeps = 0;
    bool converged = false;
    double error = 0.0;   // the last sweep's Quad norm
    bool finite = true;   // false: a sweep's sums were not finite (the loop stopped there)
};

// The momentum step, the one extrapolation of the solver: x = (1 + beta) g - beta prev, with
// a = 1 + beta (T: double, or D2 for a row's two impulses).
template <class T>
inline T extrapolate(T g, T prev, T a, T beta) {
    return a * g - beta * prev;
}

// x <- its extrapolation, prev <- the x it was given (beta = 0: x kept): a pass over
// the bodies' velocities, or over an assembled problem's impulses.
inline void extrapolate_in_place(double& x, double& prev, double a, double beta) {
    const double g = x;
    if (beta != 0.0) x = extrapolate(g, prev, a, beta);
    prev = g;
}

// Momentum's restart rule and beta sequence.
struct Momentum {
    static constexpr int kWarmup = 2;       // plain sweeps before the first extrapolation
    static constexpr double kGrowth = 3.0;  // restart when the change exceeds this x its best

    int count = 0, since = 0;  // valid outputs (<= 2), sweeps since a restart
    double best = INFINITY;    // best change norm since the last restart

    // after a sweep whose change had norm fn (sqrt of its Quad numerator, |G(x) - x| in the
    // W_kk norm): the beta the next sweep extrapolates with, or 0 for none
    double next(double fn) {
        if (count < 2) ++count;
        ++since;
        bool fresh = false;
        if (!(fn <= kGrowth * best) && std::isfinite(best)) {
            count = 1;  // the change grew: restart the sequence
            since = 1;
            best = fn;
            fresh = true;
        }
        if (fn < best) best = fn;
        if (fresh || count < 2 || since <= kWarmup) return 0.0;
        return double(since - 1) / double(since + 2);
    }
};

// How a sweep treats the rows' impulses under momentum. A source with kFusedRows
// extrapolates each row's impulse as the sweep visits it (its extrapolate() moved the
// bodies' velocities already): the sweep keeps each row's impulse G, the last sweep's
// output, in prev(k) as the next sweep's G_prev, and for kMix first extrapolates it, the
// arithmetic a separate pass over the rows would do, without that pass's walk over the rows.
enum SweepMode { kPlain = 0, kKeep = 1, kMix = 2 };

// Row k's local solve within a sweep: the law solved exactly from the other rows' impulses,
// the change applied, and the row's Quad terms (W_kk norms of the change and of the impulse)
// returned as (num, den). mom_a = 1 + beta, mom_b = beta (kMix).
//
// Src (a view, copied: its pointers stay in registers) provides
//   int size(); Row& row(k); double* impulse(k) (r_n, r_t, adjacent); double* prev(k) (fused sources);
//   D2 velocity(k, row): u = H_k^T v now; void apply(k, row, D2 dr): the others see row k's change.
template <int kMode, class Src>
inline D2 update_row(const Src& src, int k, D2 mom_a, D2 mom_b) {
    auto& c = src.row(k);
    double* rk = src.impulse(k);
    D2 r0 = load2(rk);  // the impulse the local solve starts from
    if constexpr (kMode != kPlain) {
        double* pk = src.prev(k);
        const D2 g = r0;
        if constexpr (kMode == kMix) r0 = extrapolate(g, load2(pk), mom_a, mom_b);
        store2(pk, g);
    }
    // q = u - W_kk r : the row's velocity without its own impulse
    const D2 u = src.velocity(k, c);
    const D2 w1 = load2(&c.wnn), w2 = load2(&c.wnt);  // (wnn, wnt), (wnt, wtt)
    const D2 q = (u - w1 * splat(r0[0])) - w2 * splat(r0[1]);
    D2 x;
    c.status = solve_local(c, q, r0, x);
    const D2 dx = x - r0;
    src.apply(k, c, dx);
    const D2 r = r0 + dx;
    store2(rk, r);
    // (drn (W dr)_n, drt (W dr)_t) and the same for r: num and den
    const D2 pn = dx * (w1 * splat(dx[0]) + w2 * splat(dx[1]));
    const D2 pd = r * (w1 * splat(r[0]) + w2 * splat(r[1]));
    return make2(pn[0], pd[0]) + make2(pn[1], pd[1]);
}

// One sweep over src's rows in order (a template per mode: the row loop carries no branch on
// the settings); num and den summed row after row.
template <int kMode, class Src>
inline void sweep(Src src, double beta, double& num_out, double& den_out) {
    D2 acc = splat(0.0);  // (num, den)
    const D2 mom_a = splat(1.0 + beta), mom_b = splat(beta);
    const int n = src.size();
    for (int k = 0; k < n; ++k) acc = acc + update_row<kMode>(src, k, mom_a, mom_b);
    num_out = acc[0];
    den_out = acc[1];
}

template <int kMode>
using SweepMode_ = std::integral_constant<int, kMode>;

// The sweeps of one problem, until the Quad test passes or max_sweeps, each sweep done by
// do_sweep(SweepMode_<mode>{}, beta, num, den). Src also provides
//   static constexpr bool kFusedRows; void extrapolate(beta): momentum after a sweep (the
//   bodies' velocities for a fused source, else every row's impulse and what depends on it).
template <class Src, class SweepFn>
NsgsResult nsgs_with(Src& src, const NsgsSettings& s, SweepFn&& do_sweep) {
    NsgsResult res;
    res.converged = src.size() == 0;
    const bool momentum = s.acceleration == RCD_ACCEL_MOMENTUM && src.size() > 0;
    Momentum mom;
    double beta = 0.0;  // of the next sweep
    while (!res.converged && res.sweeps < s.max_sweeps) {
        double num = 0.0, den = 0.0;
        // a fused source's sweeps after the first keep each row's output, and extrapolate it
        // when the last extrapolate() had a beta
        if constexpr (Src::kFusedRows) {
            if (!momentum || res.sweeps == 0)
                do_sweep(SweepMode_<kPlain>{}, beta, num, den);
            else if (beta != 0.0)
                do_sweep(SweepMode_<kMix>{}, beta, num, den);
            else
                do_sweep(SweepMode_<kKeep>{}, beta, num, den);
        } else {
            do_sweep(SweepMode_<kPlain>{}, beta, num, den);
        }
        ++res.sweeps;
        res.error = den > 0.0 ? std::sqrt(num / den) : (num > 0.0 ? INFINITY : 0.0);
        res.converged = res.sweeps >= s.min_sweeps && res.error <= s.tol;
        if (!std::isfinite(num) || !std::isfinite(den)) {
            res.finite = false;
            break;
        }
        // the next sweep starts from the extrapolated iterate
        if (momentum && !res.converged && res.sweeps < s.max_sweeps) {
            beta = mom.next(std::sqrt(num));
            src.extrapolate(beta);
        }
    }
    return res;
}

// The sweeps in src's order, one row after another.
template <class Src>
NsgsResult nsgs(Src& src, const NsgsSettings& s) {
    return nsgs_with(src, s, [&src](auto mode, double beta, double& num, double& den) {
        sweep<decltype(mode)::value>(src, beta, num, den);
    });
}

}  // namespace rcd

#endif  // ROCKCD_NSGS_H
