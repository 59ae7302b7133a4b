// momentum.h: Nesterov momentum with adaptive restart on the NSGS sweeps (internal).
//
// One NSGS sweep is a map G: r -> r' on all impulses (two per contact row);
// the bodies' velocities v = v_free + M^-1 H r are affine in r, so an affine
// combination of iterates has the same combination of their velocities
// (exact by linearity: no pass over the rows to recompute them).
// Momentum starts the next sweep from x_{k+1} = G_k + beta_t (G_k - G_{k-1}),
// beta_t = (t - 1)/(t + 2), t the sweeps since the last restart (Nesterov's
// sequence; O'Donoghue and Candes 2015 for the restart). No extrapolation in
// the first kWarmup sweeps of a step (and after a restart); a restart (t = 1)
// when the sweep's change exceeds kGrowth times its best since the last
// restart. A step always ends on a plain sweep's output (each row's exact
// local solve), so what is reported satisfies the local laws as with plain
// NSGS, and the stopping test is NSGS's own (the Quad norm of the last
// sweep's change).
#ifndef ROCKCD_MOMENTUM_H
#define ROCKCD_MOMENTUM_H

#include <cmath>

namespace rcd {

struct Momentum {
    static constexpr int kWarmup = 2;          // plain sweeps before the first extrapolation
    static constexpr double kGrowth = 3.0;     // restart when the change exceeds this x its best

    int count = 0, since = 0;   // valid outputs (<= 2), sweeps since a restart
    double best = 0.0;          // best change norm since the last restart
    void begin() {
        count = 0;
        since = 0;
        best = INFINITY;
    }
    // after a sweep whose change had norm fn (sqrt of the Quad numerator, |G(x) - x| in the
    // W_cc norm): the beta the next sweep extrapolates with, or 0 for none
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

}  // namespace rcd

#endif  // ROCKCD_MOMENTUM_H
