// anderson.h: acceleration of the NSGS fixed-point map (internal):
// Anderson mixing (settings.acceleration RCD_ACCEL_ANDERSON, memory m =
// settings.anderson_memory) or Nesterov momentum with adaptive restart
// (RCD_ACCEL_MOMENTUM).
//
// One NSGS sweep is a map G: r -> r' on all impulses (two per contact row);
// the bodies' velocities v = v_free + M^-1 H r are affine in r, so any affine
// combination of iterates has the same combination of their velocities
// (exact by linearity: no pass over the rows to recompute them).
//
// Anderson (type II, memory m): from the last m+1 sweeps' outputs G_j and
// residuals f_j = G(x_j) - x_j, in the norm of the Quad test (each row's
// diagonal Delassus block W_cc: |f|^2 = sum f_c^T W_cc f_c), solve the small
// least squares  gamma = argmin | f_k - sum_i gamma_i (f_k - f_i) |  and start
// the next sweep from  x_{k+1} = G_k - sum_i gamma_i (G_k - G_i).
// Momentum: x_{k+1} = G_k + beta_t (G_k - G_{k-1}), beta_t = (t - 1)/(t + 2),
// t the sweeps since the last restart (Nesterov's sequence; O'Donoghue and
// Candes 2015 for the restart).
//
// Safeguards: no mixing in the first kWarmup sweeps of a step (and after a
// restart); a restart of the memory (and of t) when |f| exceeds a multiple of
// the best |f| since the last restart, or when the Anderson coefficients are
// not finite or larger than kMaxGamma. A step always ends on a plain sweep's
// output (each row's exact local solve), so what is reported satisfies the
// local laws as with plain NSGS, and the stopping test is NSGS's own (the
// Quad norm of the last sweep's change).
#ifndef ROCKCD_ANDERSON_H
#define ROCKCD_ANDERSON_H

#include <Eigen/Core>
#include <cmath>

namespace rcd {

// Momentum on plain (non-symmetric) sweeps, fused into one pass over the rows
// and one over the bodies: the same restart rule and sequence as
// SweepAccelerator's momentum, with the sweep's residual norm taken from the
// sweep's own Quad numerator (sum of dr^T W_cc dr = |G(x) - x|^2 in the same
// norm), so it needs no history beyond the last sweep's output.
struct FusedMomentum {
    int count = 0, since = 0;   // valid outputs (<= 2), sweeps since a restart
    double best = 0.0;          // best residual norm since the last restart
    void begin() {
        count = 0;
        since = 0;
        best = INFINITY;
    }
    // after a sweep whose change had norm fn: the beta to mix with, or 0 for no mixing
    double next(double fn);
};

class SweepAccelerator {
public:
    // Start a step. m: Anderson memory (>= 1), or 0 for momentum; n_rows:
    // contact rows (2 impulses each); n_vel: velocity entries (3 per body);
    // w3 [n_rows x 3]: wnn, wnt, wtt of each row; x0 [2 n_rows]: the impulses
    // the first sweep starts from.
    void begin(int m, int n_rows, int n_vel, const double* w3, const double* x0);

    // After a sweep, the caller has put the sweep's output G(x_k) [2 n_rows]
    // into slot() and the velocities at it [n_vel] into vslot(). Returns true
    // if it mixed: the next sweep then starts from x() with velocities v();
    // else from G(x_k) itself.
    bool next();
    double* slot() { return G_.col(head_).data(); }
    double* vslot() { return V_.col(head_).data(); }
    const double* x() const { return x_.data(); }
    const double* v() const { return v_.data(); }

    int mixed = 0;     // mixing steps of the current step
    int restarts = 0;  // restarts of the current step

    static constexpr int kWarmup = 2;                   // plain sweeps before the first mixing
    static constexpr double kAndersonGrowth = 1.1;      // Anderson: restart when |f| > this x best
    static constexpr double kMomentumGrowth = 3.0;      // momentum: the same
    static constexpr double kMaxGamma = 1e4;            // Anderson: restart when |gamma|_inf > this
    static constexpr double kRegularisation = 1e-12;    // Anderson: relative shift of the normal equations

private:
    void restart();  // keep only the newest column

    bool momentum_ = false;
    FusedMomentum mom_;                     // momentum: the restart rule and beta
    int cols_ = 0, n_ = 0, nv_ = 0;
    int count_ = 0, head_ = 0, since_ = 0;  // valid columns, the next column, sweeps since a restart
    int x_col_ = -1;                        // >= 0: the last sweep started from that column of G
    double best_ = 0.0;                     // best |f| since the last restart
    Eigen::VectorXd l_;           // [3 n_rows] W_cc = L L^T: l11, l12, l22 of each row
    Eigen::VectorXd x_, v_;       // the mixed iterate and its velocities
    Eigen::MatrixXd G_, Fs_, V_;  // ring of the last sweeps: outputs, L^T (G - x), velocities
    Eigen::MatrixXd K_;           // Fs^T Fs over the ring
};

}  // namespace rcd

#endif  // ROCKCD_ANDERSON_H
