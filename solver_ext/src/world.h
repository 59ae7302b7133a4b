// world.h: the solver's world, what persists from one step to the next, and
// the step context, what one step builds and its phases share (internal).
//
// A step (do_step, integrate.cpp) runs its phases in order, Box2D's way,
// each a World function taking the step context:
//   prepare     geometry at the start of the step, bond points, detection
//               (broad and narrow phase, collide.cpp), the laws' targets (prepare.cpp)
//   warm_start  the free velocities, the impulses the sweeps start from (prepare.cpp)
//   solve       the visiting order and NSGS on compact hot rows (step_solve.cpp,
//               the one driver of nsgs.h)
//   update_bonds  energies, bond states, the impulses kept for the next warm start (integrate.cpp)
//   integrate   positions (integrate.cpp)
// Validation, construction and the C edge are in solver.cpp; the physics is
// derived at the top of solver.cpp. The C edge keeps the last step's context:
// rcd_world_get_contacts and rcd_world_get_problem read it.
#ifndef ROCKCD_WORLD_H
#define ROCKCD_WORLD_H

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "c_edge.h"
#include "collide.h"
#include "rockcd_solver.h"
#include "rows.h"

namespace rcd {

inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
inline Vec2 perp(const Vec2& a) { return Vec2(-a.y(), a.x()); }
inline Vec2 rot(double c, double s, const Vec2& x) {
    return Vec2(c * x.x() - s * x.y(), s * x.x() + c * x.y());
}

// splitmix64 (Steele, Lea & Flood 2014): a specified generator, so that a
// seeded order is the same everywhere
struct SplitMix64 {
    uint64_t x = 0;
    void seed(uint64_t s) { x = s; }
    uint64_t next() {
        uint64_t z = (x += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    // uniform in [0, n) by rejection (no modulo bias)
    uint64_t below(uint64_t n) {
        const uint64_t lim = UINT64_MAX - UINT64_MAX % n;
        uint64_t v;
        do v = next(); while (v >= lim);
        return v % n;
    }
};

// A row's share of the platens' forces: an impulse P acts +P on body b and
// -P on body a, so the row adds driven * P.d / h to F_driven (the reaction on
// the driven body, against d) and fixed * P.d / h to F_fixed (along d). One
// table for the forces recorded after a step (World::update_bonds) and
// the force balance a step reports (World::solve, F_driven - F_fixed).
struct PlatenShare {
    double driven, fixed;  // -1, 0 or +1 each
    bool any() const { return driven != 0.0 || fixed != 0.0; }
};
inline PlatenShare platen_share(int kind_a, int kind_b) {
    return {(kind_b == RCD_BODY_DRIVEN ? -1.0 : 0.0) + (kind_a == RCD_BODY_DRIVEN ? 1.0 : 0.0),
            (kind_b == RCD_BODY_FIXED ? 1.0 : 0.0) - (kind_a == RCD_BODY_FIXED ? 1.0 : 0.0)};
}

// The bond law (settings.softening) in one place: the opening or slip at which a point breaks
// (World::update_bonds) and the share of its full limit left at an opening or slip g (World::prepare).
inline double break_opening(const rcd_settings& cfg) {
    return cfg.softening == RCD_SOFTEN_LINEAR ? 2.0 * cfg.delta_c : cfg.delta_c;
}
inline double limit_left(const rcd_settings& cfg, double g) {
    return cfg.softening == RCD_SOFTEN_LINEAR ? std::max(0.0, 1.0 - g / break_opening(cfg)) : 1.0;
}

// What one step builds, and what the C edge reads after it (the last step's rows).
// Its vectors keep their capacity from one step to the next.
// The layout of a banded sweep's hot rows: unit u is rows [unit[u], unit[u + 1]); phase p is
// units [phase[p], phase[p + 1]), no two of which share a moving body; rows from tail on are
// swept one after another last.
struct BandLayout {
    std::vector<int> unit, phase;
    int tail = 0;
};

struct StepContext {
    double h = 0.0, theta = 0.0, t_mid = 0.0;  // step [s], Moreau–Jean theta, time of the step's forces [s]
    std::vector<BodyState> before;         // v- (and the state a failed step restores)
    std::vector<Body> saved;               // the bodies' poses at the start (restored on failure)
    std::vector<BodyState> free_state;     // v- + h M^-1 f, before the warm start (rcd_world_get_problem)
    std::vector<Vec2> world_verts;         // polygons at the start of the step [m]
    std::vector<Aabb> boxes;               // their boxes, grown by the alert distance
    std::vector<std::pair<int, int>> pairs;  // candidate pairs of the broad phase
    std::vector<Contact> contacts;         // the step's rows: bond points, then detected contacts
    std::vector<int> order, scratch;       // the sweep's visiting order (indices into contacts)
    std::vector<HotRow> hot;               // what the sweep reads and writes, in visiting order
    std::vector<double> mom_prev;          // momentum: the last sweep's impulses (2 a row), velocities (3 a body)
    // a banded sweep (RCD_ORDER_BANDED): its layout, each row's unit, each row's (num, den) of the Quad norm
    BandLayout bands;
    std::vector<int> unit_of;
    std::vector<double> contrib;
    // the step's results
    double f_driven = 0.0, f_fixed = 0.0, f_applied = 0.0;  // [N/m]
    int sweeps = 0;
    double error = 0.0;
    int n_active = 0;     // frictional contacts in compression
    std::string failure;  // why the step failed, when it knows (else the caller's generic message)
};

// What persists between steps: settings, bodies, bonds, the frictional warm start, the
// counters and energies.
struct World {
    rcd_settings cfg;
    std::vector<Body> bodies;
    std::vector<BodyState> state;
    std::vector<Vec2> local_verts;         // polygons in the bodies' frames [m]
    std::vector<double> radius;            // per body: largest distance of a vertex from its centre of mass [m]
    std::vector<uint8_t> movable;
    std::vector<BondPoint> bonds;
    std::vector<int> iface_alive;          // per interface: intact points left
    std::vector<std::pair<int, int>> iface_bodies;
    std::vector<uint64_t> bonded_pairs;    // sorted keys of pairs with a live interface
    std::vector<int> bonded_start, bonded_with;  // per body: its partners in bonded_pairs (CSR)
    std::unordered_map<uint64_t, std::pair<double, double>> warm;  // frictional warm start, by contact key
    BroadPhase broad;
    SplitMix64 rng;                        // the seeded visiting order
    int threads = 1;                       // of a banded sweep (rcd_world_set_threads); no result depends on it
    static constexpr int kBandCells = 200, kMaxBands = 8;  // a band per 200 free cells, 2 to 8 of them
    int n_bands = 0;
    std::vector<int> band;                 // per body: its band (-1: it does not move); set at the first step
    double weight_along_drive = 0.0;       // sum of m g.d over free bodies [N/m]
    int driven = -1;
    Vec2 drive_dir{0.0, -1.0};
    double driven_x0 = 0.0;  // initial position along drive_dir
    int64_t step = 0;
    double time = 0.0;
    // energies and counters [J/m]
    double E_n = 0.0, E_t = 0.0, W_n = 0.0, W_t = 0.0, W_fric = 0.0, W_ext = 0.0;
    int n_intact_ifaces = 0, n_intact_points = 0;

    static uint64_t pair_key(int i, int j) {
        if (i > j) std::swap(i, j);
        return (static_cast<uint64_t>(i) << 32) | static_cast<uint32_t>(j);
    }
    // a scan of i's few bonded partners (a binary search of bonded_pairs
    // per candidate pair was a measurable share of the broad phase)
    bool is_bonded(int i, int j) const {
        for (int k = bonded_start[i], e = bonded_start[i + 1]; k < e; ++k)
            if (bonded_with[k] == j) return true;
        return false;
    }

    void rebuild_bonded_pairs() {
        bonded_pairs.clear();
        for (size_t k = 0; k < iface_alive.size(); ++k)
            if (iface_alive[k] > 0)
                bonded_pairs.push_back(pair_key(iface_bodies[k].first, iface_bodies[k].second));
        std::sort(bonded_pairs.begin(), bonded_pairs.end());
        bonded_pairs.erase(std::unique(bonded_pairs.begin(), bonded_pairs.end()), bonded_pairs.end());
        // the same pairs per body, both ways (CSR)
        const size_t nb = bodies.size();
        bonded_start.assign(nb + 1, 0);
        for (uint64_t key : bonded_pairs) {
            ++bonded_start[(key >> 32) + 1];
            ++bonded_start[(key & 0xffffffffu) + 1];
        }
        for (size_t i = 0; i < nb; ++i) bonded_start[i + 1] += bonded_start[i];
        bonded_with.resize(bonded_start[nb]);
        std::vector<int> fill(bonded_start.begin(), bonded_start.end() - 1);
        for (uint64_t key : bonded_pairs) {
            const int i = static_cast<int>(key >> 32), j = static_cast<int>(key & 0xffffffffu);
            bonded_with[fill[i]++] = j;
            bonded_with[fill[j]++] = i;
        }
    }

    // the drive at time t: off before drive_start, then the force ramp or the ramped speed
    double applied_force(double t) const {
        return cfg.drive_mode == RCD_DRIVE_FORCE ? cfg.drive_rate * std::max(0.0, t - cfg.drive_start) : 0.0;
    }
    double drive_speed(double t) const {
        if (cfg.drive_mode != RCD_DRIVE_VELOCITY || t <= cfg.drive_start) return 0.0;
        const double ramp = cfg.drive_ramp > 0.0 ? std::min(1.0, (t - cfg.drive_start) / cfg.drive_ramp) : 1.0;
        return cfg.drive_rate * ramp;
    }

    double kinetic() const {
        double k = 0.0;
        for (size_t i = 0; i < bodies.size(); ++i) {
            const Body& b = bodies[i];
            if (b.kind == RCD_BODY_FIXED) continue;
            if (b.kind == RCD_BODY_DRIVEN && cfg.drive_mode == RCD_DRIVE_VELOCITY) continue;
            const BodyState& s = state[i];
            k += 0.5 * b.mass * s.v.squaredNorm() + 0.5 * b.inertia * s.w * s.w;
        }
        return k;
    }

    // fill the kinematic rows of a contact from its point, normal and bodies
    void fill_row(Contact& c, const Vec2& p) const;

    // a row whose local Delassus block is singular (no free body) is dropped
    static bool usable(const Contact& c) {
        return c.wnn + c.wtt > 0.0;
    }

    inline void rel_vel(const Contact& c, double& un, double& ut) const { rcd::rel_vel(state.data(), c, un, ut); }

    inline void apply(const Contact& c, double drn, double drt) { apply_impulse(state.data(), c, drn, drt); }

    // ---- the phases of a step -------------------------------------------------
    // prepare: geometry at the start of the step, the rows (bond points, then detected contacts)
    void prepare(StepContext& ctx);
    void update_geometry(StepContext& ctx);
    void set_unilateral(Contact& c, double g, double mu, const StepContext& ctx) const;

    // warm start: the free velocities, then every row's starting impulse applied to the bodies
    void warm_start(StepContext& ctx);

    // solve: the visiting order (a seeded shuffle, then the interleave), then NSGS
    void solve(StepContext& ctx, rcd_step_stats& st);
    void order_rows(StepContext& ctx);
    void band_rows(StepContext& ctx);
    void assign_bands();

    // update bonds: energies, bond states, the impulses kept for the next warm start, the
    // platens' forces; returns the bond points broken
    int update_bonds(StepContext& ctx);

    // integrate: positions
    void integrate(const StepContext& ctx);

    // false once a velocity, or the kinetic energy it carries, is no longer
    // finite: a diverging iteration may overflow the kinetic energy while
    // the velocities are still finite numbers
    bool finite_state() const {
        for (const BodyState& s : state)
            if (!std::isfinite(s.v.x()) || !std::isfinite(s.v.y()) || !std::isfinite(s.w)) return false;
        return std::isfinite(kinetic());
    }

    // the physical bound on a step (a clean error, the same on every machine, long before
    // anything overflows): no body may move by more than its own radius in one step. Contact
    // detection cannot follow such a motion, and a diverging iteration crosses it within a few
    // steps of its onset, whatever the arithmetic. Sets ctx.failure and returns true if crossed.
    bool moved_too_far(StepContext& ctx) const;

    // a bond row no impulse moves (between a fixed body and a velocity-driven platen: W_cc = 0)
    // whose prescribed motion closes it: no finite impulse satisfies its law (sets ctx.failure)
    bool rigid_bond_compressed(StepContext& ctx) const;

    // one series row (rcd_series_column) after the step ctx
    void record(const StepContext& ctx, double* row) const {
        row[RCD_COL_TIME] = time;
        row[RCD_COL_F_APPLIED] = ctx.f_applied;
        row[RCD_COL_F_DRIVEN] = ctx.f_driven;
        row[RCD_COL_F_FIXED] = ctx.f_fixed;
        row[RCD_COL_DISP] = driven >= 0 ? bodies[driven].x.dot(drive_dir) - driven_x0 : 0.0;
        row[RCD_COL_VEL] = driven >= 0 ? state[driven].v.dot(drive_dir) : 0.0;
        row[RCD_COL_E_N] = E_n;
        row[RCD_COL_E_T] = E_t;
        row[RCD_COL_W_N] = W_n;
        row[RCD_COL_W_T] = W_t;
        row[RCD_COL_W_FRIC] = W_fric;
        row[RCD_COL_KINETIC] = kinetic();
        row[RCD_COL_W_EXT] = W_ext;
        row[RCD_COL_N_INTACT_BONDS] = n_intact_ifaces;
        row[RCD_COL_N_INTACT_POINTS] = n_intact_points;
        row[RCD_COL_N_CONTACTS] = ctx.n_active;
        row[RCD_COL_SWEEPS] = ctx.sweeps;
        row[RCD_COL_ERROR] = ctx.error;
    }

    // one Moreau–Jean step; false on a numerical failure (state restored; ctx.failure may say why)
    bool do_step(StepContext& ctx, rcd_step_stats& st);
};

void validate_settings(const rcd_settings& s);

}  // namespace rcd

#endif  // ROCKCD_WORLD_H
