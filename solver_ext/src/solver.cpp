// solver.cpp: Moreau–Jean contact dynamics of bonded rigid polygons.
//
// Derivation
// ----------
// Bodies are rigid polygons with 3 dof q = (x, y, phi) and generalised
// velocity v. Over a step h the Moreau–Jean theta-method reads
//
//     M (v+ - v-) = h f(t + theta h) + H r,     q+ = q- + h ((1-theta) v- + theta v+),
//
// with r the contact impulses over the step. At a contact point between
// bodies a and b with normal n (from a to b) and tangent t = perp(n), the
// local relative velocity u = (u_n, u_t) = H^T v is the velocity of b's
// material point minus a's; the impulse r = (r_n, r_t) acts on b and -r on a.
// Eliminating v gives the local problem  u+ = W r + u_free  with the Delassus
// operator W = H^T M^-1 H, never assembled: the nonsmooth Gauss–Seidel (NSGS)
// sweep visits the contacts one at a time, takes the other contacts' impulses
// as known through the current body velocities (q = u - W_cc r_c), solves the
// 2x2 problem exactly, and applies the impulse change to the two bodies.
//
// Every law here is one 2x2 problem with the parameters (A, T0, mu_T, b):
//
//     normal:      r_n >= -A,  u_n >= b_n,  (r_n + A)(u_n - b_n) = 0
//     tangential:  |r_t| <= T(r_n) = T0 + mu_T max(r_n, 0),
//                  |r_t| < T  =>  u_t = b_t,   else r_t = -T sign(u_t - b_t)
//
//  - Signorini–Coulomb (broken bonds, platens, new contacts): A = 0, T0 = 0,
//    mu_T = mu; b_n from the gap (position-level where the gap is open).
//  - intact bond (share s): A = C_n s h (tension cut-off), T0 = C_t s h
//    (Tresca), mu_T = 0 or mu (Mohr–Coulomb option); b = -beta e / h pulls
//    back the drift e of the interface from its plastic reference.
// W is symmetric positive definite for any contact with a free body, so the
// exact solution is found by enumerating the cases (closed/open x stick/
// slide+/slide-) and keeping the first whose inequalities hold.
//
// Bonds (MODEL.md §3): while a point is at its tensile limit its opening
// accumulates, g_n += h u_n^theta; at its shear limit its slip accumulates,
// g_t += h |u_t^theta|. The point breaks when g_n >= delta_c (traction) or
// g_t >= delta_c (shear), whichever first, and then behaves as a frictional
// contact. An interface whose two points are broken is retired and its cell
// pair goes to the general polygon detection.
//
// Energies: with theta = 1/2, (v+ - v-).M.(v+ + v-)/2 is exactly the kinetic
// energy change, so  dK = h f.v^theta + sum_c r_c.u_c^theta.  The contact
// terms are split into bond opening (W_n), bond slip (W_t) and frictional
// contacts (W_fric); the balance W_ext = K + W_n + W_t + W_fric closes to
// round-off for theta = 1/2 and shows the scheme's dissipation otherwise.
//
// Convergence ("Quad" norm, in the spirit of LMGC90's QuadWR):
//     err = sqrt( sum_c dr_c . W_cc dr_c / sum_c r_c . W_cc r_c ),
// dr_c the change of contact c's impulse over one sweep: the RMS velocity
// change a sweep makes, relative to the velocity scale of the impulses.
#include "rockcd_solver.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "active_set.h"
#include "collide.h"
#include "local_law.h"  // solve_local: the exact 2x2 solve, shared with local_nsgs.cpp
#include "rows.h"

namespace rcd {

namespace {

inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
inline Vec2 perp(const Vec2& a) { return Vec2(-a.y(), a.x()); }
inline Vec2 rot(double c, double s, const Vec2& x) {
    return Vec2(c * x.x() - s * x.y(), s * x.x() + c * x.y());
}

struct InvalidInput : std::runtime_error {
    using std::runtime_error::runtime_error;
};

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

// The exact 2x2 solve of every law, solve_local, lives in local_law.h.

}  // namespace

struct World {
    rcd_settings cfg;
    std::vector<Body> bodies;
    std::vector<BodyState> state;
    // free velocities of the last step, v- + h M^-1 f, before the warm start
    // is applied (filled in free_velocities; read by rcd_world_get_problem)
    std::vector<BodyState> free_state;
    std::vector<Vec2> local_verts, world_verts;
    std::vector<Aabb> boxes;
    std::vector<uint8_t> movable;
    std::vector<BondPoint> bonds;
    std::vector<int> iface_alive;          // per interface: intact points left
    std::vector<std::pair<int, int>> iface_bodies;
    std::vector<uint64_t> bonded_pairs;    // sorted keys of pairs with a live interface
    std::vector<Contact> contacts;         // this step's rows
    std::vector<int> order, scratch;       // the sweep's visiting order (indices into contacts)
    std::vector<HotRow> hot;               // what the sweep reads and writes, in visiting order
    std::unordered_map<uint64_t, std::pair<double, double>> warm;  // frictional warm start
    std::vector<std::pair<int, int>> pairs;
    BroadPhase broad;
    SplitMix64 rng;
    std::vector<BodyDofs> dofs;            // velocity unknowns per body (Newton method)
    std::vector<std::pair<int, double>> platen_rows;  // rows on a platen, sign in F_driven - F_fixed
    double weight_along_drive = 0.0;       // sum of m g.d over free bodies [N/m]
    int n_dofs = 0;
    ActiveSetSolver newton;
    int driven = -1;
    Vec2 drive_dir{0.0, -1.0};
    double driven_x0 = 0.0;  // initial position along drive_dir
    int64_t step = 0;
    double time = 0.0;
    // energies and counters [J/m]
    double E_n = 0.0, E_t = 0.0, W_n = 0.0, W_t = 0.0, W_fric = 0.0, W_ext = 0.0;
    int n_intact_ifaces = 0, n_intact_points = 0;
    // last step's results
    double f_driven = 0.0, f_fixed = 0.0, f_applied = 0.0;
    int last_sweeps = 0;
    double last_error = 0.0;
    int n_active = 0;

    static uint64_t pair_key(int i, int j) {
        if (i > j) std::swap(i, j);
        return (static_cast<uint64_t>(i) << 32) | static_cast<uint32_t>(j);
    }
    bool is_bonded(int i, int j) const {
        return std::binary_search(bonded_pairs.begin(), bonded_pairs.end(), pair_key(i, j));
    }

    void rebuild_bonded_pairs() {
        bonded_pairs.clear();
        for (size_t k = 0; k < iface_alive.size(); ++k)
            if (iface_alive[k] > 0)
                bonded_pairs.push_back(pair_key(iface_bodies[k].first, iface_bodies[k].second));
        std::sort(bonded_pairs.begin(), bonded_pairs.end());
        bonded_pairs.erase(std::unique(bonded_pairs.begin(), bonded_pairs.end()), bonded_pairs.end());
    }

    double applied_force(double t) const {
        return cfg.drive_mode == RCD_DRIVE_FORCE ? cfg.drive_rate * t : 0.0;
    }
    double drive_speed(double t) const {
        if (cfg.drive_mode != RCD_DRIVE_VELOCITY) return 0.0;
        const double ramp = cfg.drive_ramp > 0.0 ? std::min(1.0, t / cfg.drive_ramp) : 1.0;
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

    // ---- phase 1: geometry at the start of the step -------------------------
    void update_geometry() {
        for (size_t i = 0; i < bodies.size(); ++i) {
            const Body& b = bodies[i];
            const double c = std::cos(b.phi), s = std::sin(b.phi);
            Aabb box{Vec2(1e300, 1e300), Vec2(-1e300, -1e300)};
            for (int k = 0; k < b.nv; ++k) {
                const Vec2 p = b.x + rot(c, s, local_verts[b.v0 + k]);
                world_verts[b.v0 + k] = p;
                box.lo = box.lo.cwiseMin(p);
                box.hi = box.hi.cwiseMax(p);
            }
            box.lo.array() -= cfg.alert;
            box.hi.array() += cfg.alert;
            boxes[i] = box;
        }
    }

    // fill the kinematic rows of a contact from its point, normal and bodies
    void fill_row(Contact& c, const Vec2& p) const {
        const Body& A = bodies[c.a];
        const Body& B = bodies[c.b];
        const BodyState& sa = state[c.a];
        const BodyState& sb = state[c.b];
        const Vec2 ra = p - A.x, rb = p - B.x;
        c.t = perp(c.n);
        c.p = p;
        c.cna = cross(ra, c.n);
        c.cta = cross(ra, c.t);
        c.cnb = cross(rb, c.n);
        c.ctb = cross(rb, c.t);
        auto fill = [](const BodyState& s, const Vec2& d, double cr, double* j) {
            j[0] = s.axx * d.x() + s.axy * d.y();
            j[1] = s.axy * d.x() + s.ayy * d.y();
            j[2] = s.inv_i * cr;
        };
        fill(sa, c.n, c.cna, c.ja_n);
        fill(sa, c.t, c.cta, c.ja_t);
        fill(sb, c.n, c.cnb, c.jb_n);
        fill(sb, c.t, c.ctb, c.jb_t);
        // W = J_a M_a^-1 J_a^T + J_b M_b^-1 J_b^T
        c.wnn = c.n.x() * (c.ja_n[0] + c.jb_n[0]) + c.n.y() * (c.ja_n[1] + c.jb_n[1]) +
                c.cna * c.ja_n[2] + c.cnb * c.jb_n[2];
        c.wnt = c.t.x() * (c.ja_n[0] + c.jb_n[0]) + c.t.y() * (c.ja_n[1] + c.jb_n[1]) +
                c.cta * c.ja_n[2] + c.ctb * c.jb_n[2];
        c.wtt = c.t.x() * (c.ja_t[0] + c.jb_t[0]) + c.t.y() * (c.ja_t[1] + c.jb_t[1]) +
                c.cta * c.ja_t[2] + c.ctb * c.jb_t[2];
        // a body that moves along one axis only (driven) makes W rank 1 with a
        // fixed partner: a tiny diagonal shift keeps the 2x2 solve regular and
        // picks the minimum-norm impulse in the blocked direction
        const double reg = 1e-12 * (c.wnn + c.wtt);
        c.wnn += reg;
        c.wtt += reg;
        c.idet = 1.0 / (c.wnn * c.wtt - c.wnt * c.wnt);
    }

    // a row whose local Delassus block is singular (no free body) is dropped
    static bool usable(const Contact& c) {
        return c.wnn + c.wtt > 0.0;
    }

    inline void rel_vel(const Contact& c, double& un, double& ut) const {
        const BodyState& sa = state[c.a];
        const BodyState& sb = state[c.b];
        const Vec2 dv = sb.v - sa.v;
        un = c.n.dot(dv) + c.cnb * sb.w - c.cna * sa.w;
        ut = c.t.dot(dv) + c.ctb * sb.w - c.cta * sa.w;
    }

    inline void apply(const Contact& c, double drn, double drt) {
        BodyState& sa = state[c.a];
        BodyState& sb = state[c.b];
        sb.v.x() += c.jb_n[0] * drn + c.jb_t[0] * drt;
        sb.v.y() += c.jb_n[1] * drn + c.jb_t[1] * drt;
        sb.w += c.jb_n[2] * drn + c.jb_t[2] * drt;
        sa.v.x() -= c.ja_n[0] * drn + c.ja_t[0] * drt;
        sa.v.y() -= c.ja_n[1] * drn + c.ja_t[1] * drt;
        sa.w -= c.ja_n[2] * drn + c.ja_t[2] * drt;
    }

    // ---- phase 2: prepare contacts (bond points, then detected contacts) -----
    void prepare_contacts(const StepContext& ctx) {
        contacts.clear();
        const double h = ctx.h, beta = cfg.gap_correction;
        for (size_t k = 0; k < bonds.size(); ++k) {
            BondPoint& bp = bonds[k];
            if (iface_alive[bp.iface] == 0) continue;  // retired interface
            const Body& A = bodies[bp.a];
            const Body& B = bodies[bp.b];
            const double ca = std::cos(A.phi), sa = std::sin(A.phi);
            const double cb = std::cos(B.phi), sb = std::sin(B.phi);
            const Vec2 xa = A.x + rot(ca, sa, bp.la), xb = B.x + rot(cb, sb, bp.lb);
            Vec2 n = rot(ca, sa, bp.na) - rot(cb, sb, bp.nb);
            n.normalize();
            Contact c{};
            c.a = bp.a;
            c.b = bp.b;
            c.bond = static_cast<int>(k);
            c.n = n;
            fill_row(c, 0.5 * (xa + xb));
            const Vec2 d = xb - xa;
            const double g = d.dot(n), s = d.dot(perp(n));
            c.gap = g;
            if (bp.state == RCD_BOND_INTACT) {
                c.A = cfg.cn * bp.share * h;
                c.T0 = cfg.ct * bp.share * h;
                c.muT = cfg.mohr_coulomb ? cfg.mu : 0.0;
                c.bn = -beta * (g - bp.g_ref) / h;
                c.bt = -beta * (s - bp.s_ref) / h;
            } else {
                set_unilateral(c, g, cfg.mu, ctx);
            }
            // warm start; 2 = linear extrapolation of the last two steps' impulses
            c.rn = cfg.warm_start ? bp.rn + (cfg.warm_start == 2 ? bp.rn - bp.rn_prev : 0.0) : 0.0;
            c.rt = cfg.warm_start ? bp.rt + (cfg.warm_start == 2 ? bp.rt - bp.rt_prev : 0.0) : 0.0;
            c.key = 0;
            c.status = 0;
            c.set_n = bp.set_n;
            c.set_t = bp.set_t;
            contacts.push_back(c);
        }
        // detected contacts between bodies without a live interface
        broad.find_pairs(boxes, movable, [this](int i, int j) { return is_bonded(i, j); }, pairs);
        Manifold m;
        for (const auto& pr : pairs) {
            const Body& A = bodies[pr.first];
            const Body& B = bodies[pr.second];
            collide_polygons(PolyView{&world_verts[A.v0], A.nv}, PolyView{&world_verts[B.v0], B.nv},
                             cfg.alert, m);
            const bool wall = A.kind != RCD_BODY_FREE || B.kind != RCD_BODY_FREE;
            for (int k = 0; k < m.n; ++k) {
                Contact c{};
                c.a = pr.first;
                c.b = pr.second;
                c.bond = -1;
                c.n = m.normal;
                fill_row(c, m.point[k]);
                c.gap = m.gap[k];
                set_unilateral(c, m.gap[k], wall ? cfg.mu_wall : cfg.mu, ctx);
                c.key = (pair_key(pr.first, pr.second) * 1000003ull) ^ m.id[k];
                c.rn = c.rt = 0.0;
                if (cfg.warm_start) {
                    auto it = warm.find(c.key);
                    if (it != warm.end()) {
                        c.rn = it->second.first;
                        c.rt = it->second.second;
                    }
                }
                c.status = 0;
                c.set_n = c.set_t = 2;
                if (usable(c)) contacts.push_back(c);
            }
        }
        for (Contact& c : contacts) rel_vel(c, c.un0, c.ut0);  // u- (before free velocities)
    }

    void set_unilateral(Contact& c, double g, double mu, const StepContext& ctx) const {
        double un, ut;
        rel_vel(c, un, ut);
        const double g_pred = g + ctx.h * (1.0 - ctx.theta) * un;
        c.A = 0.0;
        c.T0 = 0.0;
        c.muT = mu;
        c.bn = g_pred > 0.0 ? -g_pred / (ctx.h * ctx.theta) : -cfg.gap_correction * std::min(g, 0.0) / ctx.h;
        c.bt = 0.0;
    }

    // ---- phase 3: free velocities and warm start --------------------------
    void free_velocities(const StepContext& ctx) {
        const double h = ctx.h;
        for (size_t i = 0; i < bodies.size(); ++i) {
            const Body& b = bodies[i];
            BodyState& s = state[i];
            if (b.kind == RCD_BODY_FIXED) continue;
            if (b.kind == RCD_BODY_DRIVEN && cfg.drive_mode == RCD_DRIVE_VELOCITY) {
                s.v = drive_dir * drive_speed(time + h);
                s.w = 0.0;
                continue;
            }
            Vec2 f = b.mass * Vec2(cfg.gravity[0], cfg.gravity[1]);
            if (b.kind == RCD_BODY_DRIVEN) f += drive_dir * applied_force(ctx.t_mid);
            s.v.x() += h * (s.axx * f.x() + s.axy * f.y());
            s.v.y() += h * (s.axy * f.x() + s.ayy * f.y());
        }
        free_state = state;  // v_free, for rcd_world_get_problem
        for (Contact& c : contacts) {
            c.rn0 = c.rn;  // the warm start, for rcd_world_get_problem
            c.rt0 = c.rt;
            apply(c, c.rn, c.rt);
        }
    }

    // ---- phase 4: the contact problem (NSGS or the Newton method) ------------
    void solve(rcd_step_stats& st) {
        order_rows();
        st.n_contacts = static_cast<int>(contacts.size());
        st.fallback = 0;
        st.residual = 0.0;
        if (cfg.method == RCD_METHOD_NEWTON) {
            const ActiveSetResult r =
                newton.solve(contacts, dofs, n_dofs, free_state, state, cfg.h, cfg.compliance, cfg.max_iterations);
            st.residual = r.residual;
            if (r.converged) {
                st.sweeps = r.iterations;
                st.converged = 1;
                st.error = 0.0;
                last_sweeps = r.iterations;
                last_error = 0.0;
                return;
            }
            // not terminated: NSGS does the step from the warm start
            st.fallback = 1;
            for (Contact& c : contacts) c.set_n = c.set_t = 2;  // no set to start the next step from
            nsgs(st);
            st.sweeps += r.iterations;
            last_sweeps = st.sweeps;
            return;
        }
        nsgs(st);
    }

    // the visiting order: a seeded shuffle, then the interleave (an index
    // permutation: the records stay where prepare_contacts put them)
    void order_rows() {
        const int nc = static_cast<int>(contacts.size());
        order.resize(nc);
        for (int k = 0; k < nc; ++k) order[k] = k;
        if (cfg.shuffle) shuffle_rows();
        // visit rows as 0, m, 1, m+1, ... (m = half): consecutive local solves
        // then rarely share a body, so one solve's velocity update does not
        // stall the next one (measured +18 % updates/s; still a fixed order)
        if (nc > 2) {
            const int m = (nc + 1) / 2;
            scratch.clear();
            for (int i = 0; i < m; ++i) {
                scratch.push_back(order[i]);
                if (i + m < nc) scratch.push_back(order[i + m]);
            }
            order.swap(scratch);
        }
    }

    // Fisher–Yates on splitmix64: the same order on every platform and
    // standard library (std::shuffle's algorithm is unspecified)
    void shuffle_rows() {
        for (size_t i = order.size(); i > 1; --i) {
            const size_t j = static_cast<size_t>(rng.below(i));
            std::swap(order[i - 1], order[j]);
        }
    }

    void nsgs(rcd_step_stats& st) {
        const int nc = static_cast<int>(contacts.size());
        // the hot fields, compact and in visiting order
        hot.resize(nc);
        for (int i = 0; i < nc; ++i) {
            const Contact& c = contacts[order[i]];
            HotRow& r = hot[i];
            r.a = c.a;
            r.b = c.b;
            r.status = 0;
            r.nx = c.n.x();
            r.ny = c.n.y();
            r.cna = c.cna;
            r.cta = c.cta;
            r.cnb = c.cnb;
            r.ctb = c.ctb;
            r.wnn = c.wnn;
            r.wnt = c.wnt;
            r.wtt = c.wtt;
            r.idet = c.idet;
            r.A = c.A;
            r.T0 = c.T0;
            r.muT = c.muT;
            r.bn = c.bn;
            r.bt = c.bt;
            r.rn = c.rn;
            r.rt = c.rt;
        }
        const double omega = cfg.omega;
        std::vector<double> dr;  // Jacobi: impulse changes of the sweep
        if (cfg.jacobi) dr.assign(2 * static_cast<size_t>(nc), 0.0);
        // the platens' force balance: rows on a driven or fixed body, with the
        // sign of their share of F_driven - F_fixed (see update_bonds_and_store)
        platen_rows.clear();
        for (int k = 0; k < nc; ++k) {
            const int ka = bodies[hot[k].a].kind, kb = bodies[hot[k].b].kind;
            const double s = (kb == RCD_BODY_DRIVEN ? -1.0 : 0.0) + (ka == RCD_BODY_DRIVEN ? 1.0 : 0.0) -
                             (kb == RCD_BODY_FIXED ? 1.0 : 0.0) + (ka == RCD_BODY_FIXED ? 1.0 : 0.0);
            if (s != 0.0) platen_rows.push_back({k, s});
        }
        auto imbalance = [&]() {
            double f = weight_along_drive;
            for (const auto& pr : platen_rows) {
                const HotRow& c = hot[pr.first];
                const Vec2 n(c.nx, c.ny);
                f += pr.second * (c.rn * n + c.rt * perp(n)).dot(drive_dir) / cfg.h;
            }
            return std::fabs(f);
        };
        int sweep = 0;
        double err = 0.0, bal = 0.0;
        bool conv = nc == 0;
        while (!conv && sweep < cfg.max_sweeps) {
            double num = 0.0, den = 0.0;
            // symmetric Gauss–Seidel: every other sweep walks the rows backwards
            const bool back = cfg.symmetric && (sweep & 1);
            for (int i = 0; i < nc; ++i) {
                const int k = back ? nc - 1 - i : i;
                HotRow& c = hot[k];
                double un, ut;
                hot_rel_vel(c, un, ut);
                // q = u - W r : the contact's velocity without its own impulse
                const double qn = un - c.wnn * c.rn - c.wnt * c.rt;
                const double qt = ut - c.wnt * c.rn - c.wtt * c.rt;
                double rn = c.rn, rt = c.rt;
                c.status = solve_local(c, qn, qt, rn, rt);
                const double drn = omega * (rn - c.rn), drt = omega * (rt - c.rt);
                if (cfg.jacobi) {
                    dr[2 * k] = drn;
                    dr[2 * k + 1] = drt;
                } else {
                    hot_apply(c, drn, drt);
                }
                c.rn += drn;
                c.rt += drt;
                num += drn * (c.wnn * drn + c.wnt * drt) + drt * (c.wnt * drn + c.wtt * drt);
                den += c.rn * (c.wnn * c.rn + c.wnt * c.rt) + c.rt * (c.wnt * c.rn + c.wtt * c.rt);
            }
            if (cfg.jacobi)
                for (int k = 0; k < nc; ++k) hot_apply(hot[k], dr[2 * k], dr[2 * k + 1]);
            ++sweep;
            err = den > 0.0 ? std::sqrt(num / den) : (num > 0.0 ? INFINITY : 0.0);
            conv = sweep >= cfg.min_sweeps && err <= cfg.tol;
            if (conv && cfg.balance_tol > 0.0) conv = (bal = imbalance()) <= cfg.balance_tol;
        }
        for (int i = 0; i < nc; ++i) {
            Contact& c = contacts[order[i]];
            c.rn = hot[i].rn;
            c.rt = hot[i].rt;
            c.status = hot[i].status;
        }
        st.sweeps = sweep;
        st.converged = conv ? 1 : 0;
        st.error = err;
        st.residual = cfg.balance_tol > 0.0 ? bal : imbalance();
        st.n_contacts = nc;
        last_sweeps = sweep;
        last_error = err;
    }

    // relative velocity of a hot row from the bodies' velocities (as rel_vel)
    inline void hot_rel_vel(const HotRow& c, double& un, double& ut) const {
        const BodyState& sa = state[c.a];
        const BodyState& sb = state[c.b];
        const double dx = sb.v.x() - sa.v.x(), dy = sb.v.y() - sa.v.y();
        un = (c.nx * dx + c.ny * dy) + c.cnb * sb.w - c.cna * sa.w;
        ut = (-c.ny * dx + c.nx * dy) + c.ctb * sb.w - c.cta * sa.w;
    }

    // v += M^-1 H r for a hot row: the Jacobian columns are formed from the
    // bodies' inverse masses with the same arithmetic as fill_row, so the
    // result is the same to the bit as with the stored ja/jb columns
    inline void hot_apply(const HotRow& c, double drn, double drt) {
        BodyState& sa = state[c.a];
        BodyState& sb = state[c.b];
        const double tx = -c.ny, ty = c.nx;
        const double bn0 = sb.axx * c.nx + sb.axy * c.ny, bn1 = sb.axy * c.nx + sb.ayy * c.ny, bn2 = sb.inv_i * c.cnb;
        const double bt0 = sb.axx * tx + sb.axy * ty, bt1 = sb.axy * tx + sb.ayy * ty, bt2 = sb.inv_i * c.ctb;
        const double an0 = sa.axx * c.nx + sa.axy * c.ny, an1 = sa.axy * c.nx + sa.ayy * c.ny, an2 = sa.inv_i * c.cna;
        const double at0 = sa.axx * tx + sa.axy * ty, at1 = sa.axy * tx + sa.ayy * ty, at2 = sa.inv_i * c.cta;
        sb.v.x() += bn0 * drn + bt0 * drt;
        sb.v.y() += bn1 * drn + bt1 * drt;
        sb.w += bn2 * drn + bt2 * drt;
        sa.v.x() -= an0 * drn + at0 * drt;
        sa.v.y() -= an1 * drn + at1 * drt;
        sa.w -= an2 * drn + at2 * drt;
    }

    // ---- phase 5: energies, bond states, stored impulses ------------------
    int update_bonds_and_store(const StepContext& ctx, const std::vector<BodyState>& before) {
        const double h = ctx.h, th = ctx.theta;
        int broken_now = 0;
        warm.clear();
        f_driven = f_fixed = 0.0;
        n_active = 0;
        for (const int idx : order) {  // in visiting order (the sums' order)
            Contact& c = contacts[idx];
            double un1, ut1;
            rel_vel(c, un1, ut1);
            const double un = (1.0 - th) * c.un0 + th * un1;  // u^theta
            const double ut = (1.0 - th) * c.ut0 + th * ut1;
            // reactions on the platens (impulse on b is +r, on a is -r)
            const Vec2 P = c.rn * c.n + c.rt * c.t;
            const int kb = bodies[c.b].kind, ka = bodies[c.a].kind;
            if (kb == RCD_BODY_DRIVEN) f_driven -= P.dot(drive_dir) / h;
            if (ka == RCD_BODY_DRIVEN) f_driven += P.dot(drive_dir) / h;
            if (kb == RCD_BODY_FIXED) f_fixed += P.dot(drive_dir) / h;
            if (ka == RCD_BODY_FIXED) f_fixed -= P.dot(drive_dir) / h;
            if (c.bond < 0) {
                W_fric -= c.rn * un + c.rt * ut;
                if (c.rn > 0.0) ++n_active;
                warm[c.key] = {c.rn, c.rt};
                continue;
            }
            BondPoint& bp = bonds[c.bond];
            bp.rn_prev = bp.rn;
            bp.rt_prev = bp.rt;
            bp.rn = c.rn;
            bp.rt = c.rt;
            bp.set_n = c.set_n;
            bp.set_t = c.set_t;
            if (bp.state != RCD_BOND_INTACT) {
                W_fric -= c.rn * un + c.rt * ut;
                if (c.rn > 0.0) ++n_active;
                continue;
            }
            W_n -= c.rn * un;
            W_t -= c.rt * ut;
            if (c.status & 1) {  // at the tensile limit: irreversible opening
                const double dg = std::max(0.0, h * un);
                bp.g_n += dg;
                bp.g_ref += dg;
            }
            if (c.status & 2) {  // at the shear limit: irreversible slip
                bp.g_t += h * std::fabs(ut);
                bp.s_ref += h * ut;
            }
            const double fn = bp.g_n / cfg.delta_c, ft = bp.g_t / cfg.delta_c;
            if (fn >= 1.0 || ft >= 1.0) {
                bp.state = fn >= ft ? RCD_BOND_BROKEN_TRACTION : RCD_BOND_BROKEN_SHEAR;
                bp.break_step = static_cast<int>(step);
                if (bp.state == RCD_BOND_BROKEN_TRACTION)
                    E_n += cfg.cn * cfg.delta_c * bp.share;
                else
                    E_t += cfg.ct * cfg.delta_c * bp.share;
                ++broken_now;
                --n_intact_points;
                if (--iface_alive[bp.iface] == 0) --n_intact_ifaces;
            }
        }
        // external work h f . v^theta
        for (size_t i = 0; i < bodies.size(); ++i) {
            const Body& b = bodies[i];
            if (b.kind == RCD_BODY_FIXED) continue;
            const Vec2 vth = (1.0 - th) * before[i].v + th * state[i].v;
            if (b.kind == RCD_BODY_DRIVEN && cfg.drive_mode == RCD_DRIVE_VELOCITY) {
                W_ext += f_driven * h * vth.dot(drive_dir);  // the drive balances the contacts
                continue;
            }
            Vec2 f = b.mass * Vec2(cfg.gravity[0], cfg.gravity[1]);
            if (b.kind == RCD_BODY_DRIVEN) f += drive_dir * applied_force(ctx.t_mid);
            W_ext += h * f.dot(vth);
        }
        if (broken_now) rebuild_bonded_pairs();
        return broken_now;
    }

    // ---- phase 6: positions --------------------------------------------------
    void integrate_positions(const StepContext& ctx, const std::vector<BodyState>& before) {
        const double h = ctx.h, th = ctx.theta;
        for (size_t i = 0; i < bodies.size(); ++i) {
            Body& b = bodies[i];
            if (b.kind == RCD_BODY_FIXED) continue;
            b.x += h * ((1.0 - th) * before[i].v + th * state[i].v);
            b.phi += h * ((1.0 - th) * before[i].w + th * state[i].w);
        }
    }

    bool finite_state() const {
        for (const BodyState& s : state)
            if (!std::isfinite(s.v.x()) || !std::isfinite(s.v.y()) || !std::isfinite(s.w)) return false;
        return true;
    }

    void record(double* row) const {
        row[RCD_COL_TIME] = time;
        row[RCD_COL_F_APPLIED] = f_applied;
        row[RCD_COL_F_DRIVEN] = f_driven;
        row[RCD_COL_F_FIXED] = f_fixed;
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
        row[RCD_COL_N_CONTACTS] = n_active;
        row[RCD_COL_SWEEPS] = last_sweeps;
        row[RCD_COL_ERROR] = last_error;
    }

    // one Moreau–Jean step; false on a numerical failure (state restored)
    bool do_step(rcd_step_stats& st, std::vector<BodyState>& before, std::vector<Body>& saved) {
        const StepContext ctx{cfg.h, cfg.theta, time + cfg.theta * cfg.h};
        f_applied = applied_force(ctx.t_mid);
        before = state;
        saved = bodies;
        update_geometry();
        prepare_contacts(ctx);
        free_velocities(ctx);
        solve(st);
        if (!finite_state()) {
            state = before;
            bodies = saved;
            return false;
        }
        st.n_broken = update_bonds_and_store(ctx, before);
        integrate_positions(ctx, before);
        ++step;
        time += cfg.h;
        return true;
    }
};

// ---------------------------------------------------------------------------
// validation and construction

namespace {

void check(bool ok, const std::string& msg) {
    if (!ok) throw InvalidInput(msg);
}
bool finite(double x) { return std::isfinite(x); }

std::string at(const char* what, int i) { return std::string(what) + "[" + std::to_string(i) + "]"; }

}  // namespace

void validate_settings(const rcd_settings& s) {
    check(finite(s.h) && s.h > 0.0, "settings.h must be a finite time step > 0 s");
    check(finite(s.theta) && s.theta >= 0.5 && s.theta <= 1.0, "settings.theta must lie in [0.5, 1]");
    check(finite(s.tol) && s.tol > 0.0, "settings.tol must be > 0");
    check(s.max_sweeps >= 1, "settings.max_sweeps must be >= 1");
    check(s.min_sweeps >= 1 && s.min_sweeps <= s.max_sweeps, "settings.min_sweeps must be in [1, max_sweeps]");
    check(finite(s.omega) && s.omega > 0.0 && s.omega < 2.0, "settings.omega must lie in (0, 2)");
    check(finite(s.gravity[0]) && finite(s.gravity[1]), "settings.gravity must be finite");
    check(finite(s.mu) && s.mu >= 0.0, "settings.mu must be >= 0");
    check(finite(s.mu_wall) && s.mu_wall >= 0.0, "settings.mu_wall must be >= 0");
    check(finite(s.cn) && s.cn >= 0.0, "settings.cn (normal cohesion) must be >= 0 Pa");
    check(finite(s.ct) && s.ct >= 0.0, "settings.ct (tangential cohesion) must be >= 0 Pa");
    check(finite(s.delta_c) && s.delta_c > 0.0, "settings.delta_c must be > 0 m");
    check(finite(s.alert) && s.alert >= 0.0, "settings.alert must be >= 0 m");
    check(finite(s.gap_correction) && s.gap_correction >= 0.0 && s.gap_correction <= 1.0,
          "settings.gap_correction must lie in [0, 1]");
    check(s.drive_mode == RCD_DRIVE_FORCE || s.drive_mode == RCD_DRIVE_VELOCITY,
          "settings.drive_mode must be 0 (force) or 1 (velocity)");
    check(finite(s.drive_rate), "settings.drive_rate must be finite");
    check(finite(s.drive_ramp) && s.drive_ramp >= 0.0, "settings.drive_ramp must be >= 0 s");
    check(finite(s.drive_dir[0]) && finite(s.drive_dir[1]) &&
              std::hypot(s.drive_dir[0], s.drive_dir[1]) > 0.0,
          "settings.drive_dir must be a finite non-zero vector");
    check(s.record_every >= 1, "settings.record_every must be >= 1");
    check(s.method == RCD_METHOD_NSGS || s.method == RCD_METHOD_NEWTON,
          "settings.method must be 0 (nsgs) or 1 (newton)");
    check(s.max_iterations >= 1, "settings.max_iterations must be >= 1");
    check(finite(s.compliance) && s.compliance > 0.0 && s.compliance <= 1e-2,
          "settings.compliance must lie in (0, 1e-2]");
    check(finite(s.balance_tol) && s.balance_tol >= 0.0, "settings.balance_tol must be >= 0 N/m (0: off)");
}

static World* build_world(const rcd_settings& cfg, const rcd_scene& sc) {
    validate_settings(cfg);
    check(sc.n_bodies >= 1, "scene.n_bodies must be >= 1");
    check(sc.n_bonds >= 0, "scene.n_bonds must be >= 0");
    check(sc.kind && sc.mass && sc.inertia && sc.pose && sc.vel && sc.vert_offset && sc.verts,
          "scene body arrays must not be NULL");
    check(sc.n_bonds == 0 || (sc.bond_bodies && sc.bond_ends), "scene bond arrays must not be NULL");
    auto W = std::make_unique<World>();
    World& w = *W;
    w.cfg = cfg;
    w.drive_dir = Vec2(cfg.drive_dir[0], cfg.drive_dir[1]).normalized();
    w.rng.seed(cfg.seed);
    const int n = sc.n_bodies;
    check(sc.vert_offset[0] == 0, "scene.vert_offset[0] must be 0");
    w.bodies.resize(n);
    w.state.resize(n);
    for (int i = 0; i < n; ++i) {
        Body& b = w.bodies[i];
        b.kind = sc.kind[i];
        check(b.kind == RCD_BODY_FREE || b.kind == RCD_BODY_FIXED || b.kind == RCD_BODY_DRIVEN,
              at("kind", i) + " must be 0 (free), 1 (fixed) or 2 (driven)");
        b.mass = sc.mass[i];
        b.inertia = sc.inertia[i];
        check(finite(b.mass) && finite(b.inertia), at("mass/inertia", i) + " must be finite");
        if (b.kind != RCD_BODY_FIXED) check(b.mass > 0.0, at("mass", i) + " must be > 0 for a free or driven body");
        if (b.kind == RCD_BODY_FREE) check(b.inertia > 0.0, at("inertia", i) + " must be > 0 for a free body");
        for (int k = 0; k < 3; ++k)
            check(finite(sc.pose[3 * i + k]) && finite(sc.vel[3 * i + k]), at("pose/vel", i) + " must be finite");
        b.x = Vec2(sc.pose[3 * i], sc.pose[3 * i + 1]);
        b.phi = sc.pose[3 * i + 2];
        BodyState& s = w.state[i];
        s.v = Vec2(sc.vel[3 * i], sc.vel[3 * i + 1]);
        s.w = sc.vel[3 * i + 2];
        s.axx = s.axy = s.ayy = s.inv_i = 0.0;
        if (b.kind == RCD_BODY_FREE) {
            s.axx = s.ayy = 1.0 / b.mass;
            s.inv_i = 1.0 / b.inertia;
        } else if (b.kind == RCD_BODY_DRIVEN) {
            if (w.driven < 0) w.driven = i;
            if (cfg.drive_mode == RCD_DRIVE_FORCE) {
                const Vec2& d = w.drive_dir;
                s.axx = d.x() * d.x() / b.mass;
                s.axy = d.x() * d.y() / b.mass;
                s.ayy = d.y() * d.y() / b.mass;
            }
            s.v = w.drive_dir * s.v.dot(w.drive_dir);
            s.w = 0.0;
        } else {
            s.v.setZero();
            s.w = 0.0;
        }
        const int v0 = sc.vert_offset[i], v1 = sc.vert_offset[i + 1];
        check(v1 - v0 >= 3, at("polygon", i) + " must have at least 3 vertices");
        b.v0 = v0;
        b.nv = v1 - v0;
    }
    const int nv = sc.vert_offset[n];
    w.local_verts.resize(nv);
    w.world_verts.resize(nv);
    for (int i = 0; i < n; ++i) {
        const Body& b = w.bodies[i];
        double size = 0.0;
        for (int k = 0; k < b.nv; ++k) {
            const double x = sc.verts[2 * (b.v0 + k)], y = sc.verts[2 * (b.v0 + k) + 1];
            check(finite(x) && finite(y), at("polygon", i) + " has a non-finite vertex");
            w.local_verts[b.v0 + k] = Vec2(x, y);
            size = std::max(size, std::hypot(x, y));
        }
        for (int k = 0; k < b.nv; ++k) {
            const Vec2& p0 = w.local_verts[b.v0 + k];
            const Vec2& p1 = w.local_verts[b.v0 + (k + 1) % b.nv];
            const Vec2& p2 = w.local_verts[b.v0 + (k + 2) % b.nv];
            check(cross(p1 - p0, p2 - p1) > -1e-12 * size * size,
                  at("polygon", i) + " is not convex and counter-clockwise (vertex " +
                      std::to_string((k + 1) % b.nv) + ")");
            check((p1 - p0).norm() > 1e-12 * size, at("polygon", i) + " has a zero-length edge");
        }
    }
    // the Newton method's unknowns: 3 dofs per free body, 1 for a force-driven platen
    w.dofs.resize(n);
    for (int i = 0; i < n; ++i) {
        BodyDofs& d = w.dofs[i];
        const Body& b = w.bodies[i];
        d.first = w.n_dofs;
        d.mass = b.mass;
        d.inertia = b.inertia;
        if (b.kind == RCD_BODY_FREE) d.n = 3;
        else if (b.kind == RCD_BODY_DRIVEN && cfg.drive_mode == RCD_DRIVE_FORCE) {
            d.n = 1;
            d.dir = w.drive_dir;
        }
        w.n_dofs += d.n;
    }
    for (int i = 0; i < n; ++i)
        if (w.bodies[i].kind == RCD_BODY_FREE)
            w.weight_along_drive += w.bodies[i].mass * Vec2(cfg.gravity[0], cfg.gravity[1]).dot(w.drive_dir);
    w.movable.resize(n);
    for (int i = 0; i < n; ++i) w.movable[i] = w.bodies[i].kind != RCD_BODY_FIXED;
    w.boxes.resize(n);
    if (w.driven >= 0) w.driven_x0 = w.bodies[w.driven].x.dot(w.drive_dir);

    // bonds: two points per interface, material points in both bodies' frames
    w.iface_alive.assign(sc.n_bonds, 2);
    w.iface_bodies.resize(sc.n_bonds);
    for (int k = 0; k < sc.n_bonds; ++k) {
        const int a = sc.bond_bodies[2 * k], b = sc.bond_bodies[2 * k + 1];
        check(a >= 0 && a < n && b >= 0 && b < n && a != b,
              at("bond_bodies", k) + " must name two different bodies in [0, n_bodies)");
        check(w.bodies[a].kind != RCD_BODY_FIXED || w.bodies[b].kind != RCD_BODY_FIXED,
              at("bond_bodies", k) + " must involve at least one free or driven body");
        const double* e = sc.bond_ends + 4 * k;
        for (int m = 0; m < 4; ++m) check(finite(e[m]), at("bond_ends", k) + " must be finite");
        const Vec2 p0(e[0], e[1]), p1(e[2], e[3]);
        const double len = (p1 - p0).norm();
        check(len > 0.0, at("bond_ends", k) + " has zero length");
        w.iface_bodies[k] = {a, b};
        const Body& A = w.bodies[a];
        const Body& B = w.bodies[b];
        // normal pointing from a to b
        Vec2 nrm = perp(p1 - p0).normalized();
        Vec2 ca = Vec2::Zero();
        for (int m = 0; m < A.nv; ++m) ca += w.local_verts[A.v0 + m];
        ca = A.x + rot(std::cos(A.phi), std::sin(A.phi), ca / A.nv);
        if (nrm.dot(0.5 * (p0 + p1) - ca) < 0.0) nrm = -nrm;
        auto to_local = [](const Body& B_, const Vec2& p) {
            const double c = std::cos(B_.phi), s = std::sin(B_.phi);
            return rot(c, -s, p - B_.x);
        };
        auto dir_local = [](const Body& B_, const Vec2& d) {
            return rot(std::cos(B_.phi), -std::sin(B_.phi), d);
        };
        for (int m = 0; m < 2; ++m) {
            BondPoint bp;
            bp.a = a;
            bp.b = b;
            bp.iface = k;
            const Vec2& p = m == 0 ? p0 : p1;
            bp.la = to_local(A, p);
            bp.lb = to_local(B, p);
            bp.na = dir_local(A, nrm);
            bp.nb = dir_local(B, -nrm);
            bp.share = 0.5 * len;
            w.bonds.push_back(bp);
        }
    }
    w.n_intact_ifaces = sc.n_bonds;
    w.n_intact_points = 2 * sc.n_bonds;
    w.rebuild_bonded_pairs();
    return W.release();
}

}  // namespace rcd

// ---------------------------------------------------------------------------
// the C edge: nothing unwinds past these functions

struct rcd_world {
    rcd::World impl;
};

namespace {

void write_err(char* err, size_t len, const char* msg) {
    if (err && len > 0) {
        std::snprintf(err, len, "%s", msg);
    }
}

template <class F>
rcd_status guarded(char* err, size_t len, F&& f) {
    try {
        write_err(err, len, "");
        return f();
    } catch (const rcd::InvalidInput& e) {
        write_err(err, len, e.what());
        return RCD_INVALID_ARGUMENT;
    } catch (const std::bad_alloc&) {
        write_err(err, len, "out of memory");
        return RCD_INTERNAL_ERROR;
    } catch (const std::exception& e) {
        write_err(err, len, (std::string("internal error: ") + e.what()).c_str());
        return RCD_INTERNAL_ERROR;
    } catch (...) {
        write_err(err, len, "internal error: unknown exception");
        return RCD_INTERNAL_ERROR;
    }
}

const char* kColumnNames =
    "time,F_applied,F_driven,F_fixed,disp,vel,E_n,E_t,W_n,W_t,W_fric,kinetic,W_ext,"
    "n_intact_bonds,n_intact_points,n_contacts,sweeps,error";

}  // namespace

extern "C" {

RCD_API int32_t rcd_abi_version(void) { return RCD_ABI_VERSION; }

RCD_API int64_t rcd_sizeof(int32_t which) {
    switch (which) {
        case 0: return sizeof(rcd_settings);
        case 1: return sizeof(rcd_scene);
        case 2: return sizeof(rcd_step_stats);
        case 3: return sizeof(rcd_bond_view);
        case 4: return sizeof(rcd_problem_rows);
        case 5: return sizeof(rcd_local_settings);
        case 6: return sizeof(rcd_local_stats);
        default: return -1;
    }
}

RCD_API rcd_settings rcd_default_settings(void) {
    rcd_settings s;
    std::memset(&s, 0, sizeof s);
    s.h = 4e-3;
    s.theta = 0.5;
    s.tol = 3e-5;
    s.max_sweeps = 5000;
    s.min_sweeps = 1;
    s.omega = 1.0;
    s.warm_start = 2;
    s.jacobi = 0;
    s.shuffle = 0;
    s.seed = 0;
    s.gravity[0] = 0.0;
    s.gravity[1] = 0.0;
    s.mu = 0.5;
    s.mu_wall = 0.5;
    s.cn = 1e4;
    s.ct = 1e4;
    s.delta_c = 0.01;
    s.mohr_coulomb = 0;
    s.alert = 1e-3;
    s.gap_correction = 0.2;
    s.drive_mode = RCD_DRIVE_FORCE;
    s.drive_rate = 0.0;
    s.drive_ramp = 0.0;
    s.drive_dir[0] = 0.0;
    s.drive_dir[1] = -1.0;
    s.record_every = 1;
    s.symmetric = 0;
    s.method = RCD_METHOD_NSGS;
    s.max_iterations = 25;
    s.compliance = 1e-8;
    s.balance_tol = 0.0;
    return s;
}

RCD_API rcd_status rcd_series_names(char* buf, size_t buf_len) {
    if (!buf || buf_len <= std::strlen(kColumnNames)) return RCD_INVALID_ARGUMENT;
    std::snprintf(buf, buf_len, "%s", kColumnNames);
    return RCD_OK;
}

RCD_API rcd_world* rcd_world_create(const rcd_settings* settings, const rcd_scene* scene, char* err,
                                    size_t err_len) {
    rcd_world* out = nullptr;
    guarded(err, err_len, [&]() {
        rcd::check(settings != nullptr && scene != nullptr, "settings and scene must not be NULL");
        rcd::World* w = rcd::build_world(*settings, *scene);
        out = new rcd_world{std::move(*w)};
        delete w;
        return RCD_OK;
    });
    return out;
}

RCD_API void rcd_world_destroy(rcd_world* world) { delete world; }

RCD_API rcd_status rcd_world_set_solver(rcd_world* world, double tol, int32_t max_sweeps, char* err,
                                        size_t err_len) {
    return guarded(err, err_len, [&]() {
        rcd::check(world != nullptr, "world is NULL");
        rcd_settings s = world->impl.cfg;
        s.tol = tol;
        s.max_sweeps = max_sweeps;
        rcd::validate_settings(s);
        world->impl.cfg = s;
        return RCD_OK;
    });
}

RCD_API rcd_status rcd_world_advance(rcd_world* world, int32_t n_steps, double stop_speed,
                                     rcd_step_stats* stats, double* series, int32_t series_cap,
                                     int32_t* n_rows, int32_t* n_done, char* err, size_t err_len) {
    return guarded(err, err_len, [&]() {
        rcd::check(world != nullptr, "world is NULL");
        rcd::check(n_steps >= 0, "n_steps must be >= 0");
        rcd::check(series_cap >= 0 && (series_cap == 0 || series != nullptr), "series buffer is NULL");
        rcd::World& w = world->impl;
        std::vector<rcd::BodyState> before;
        std::vector<rcd::Body> saved;
        int rows = 0, done = 0;
        rcd_status st = RCD_OK;
        for (int k = 0; k < n_steps; ++k) {
            rcd_step_stats s{};
            if (!w.do_step(s, before, saved)) {
                write_err(err, err_len,
                          ("non-finite velocity at step " + std::to_string(w.step) +
                           ": the time step or loading rate is too large for this scene")
                              .c_str());
                st = RCD_NUMERICAL_ERROR;
                break;
            }
            if (stats) stats[k] = s;
            ++done;
            if (w.step % w.cfg.record_every == 0 && rows < series_cap)
                w.record(series + static_cast<size_t>(rows++) * RCD_N_COLUMNS);
            if (stop_speed > 0.0 && w.driven >= 0 &&
                w.state[w.driven].v.dot(w.drive_dir) > stop_speed)
                break;
        }
        if (n_rows) *n_rows = rows;
        if (n_done) *n_done = done;
        return st;
    });
}

RCD_API rcd_status rcd_world_get_bodies(const rcd_world* world, double* pose, double* vel, char* err,
                                        size_t err_len) {
    return guarded(err, err_len, [&]() {
        rcd::check(world != nullptr, "world is NULL");
        const rcd::World& w = world->impl;
        for (size_t i = 0; i < w.bodies.size(); ++i) {
            if (pose) {
                pose[3 * i] = w.bodies[i].x.x();
                pose[3 * i + 1] = w.bodies[i].x.y();
                pose[3 * i + 2] = w.bodies[i].phi;
            }
            if (vel) {
                vel[3 * i] = w.state[i].v.x();
                vel[3 * i + 1] = w.state[i].v.y();
                vel[3 * i + 2] = w.state[i].w;
            }
        }
        return RCD_OK;
    });
}

RCD_API rcd_status rcd_world_get_bonds(const rcd_world* world, const rcd_bond_view* out, char* err,
                                       size_t err_len) {
    return guarded(err, err_len, [&]() {
        rcd::check(world != nullptr && out != nullptr, "world and out must not be NULL");
        const rcd::World& w = world->impl;
        const double h = w.cfg.h;
        for (size_t k = 0; k < w.bonds.size(); ++k) {
            const rcd::BondPoint& b = w.bonds[k];
            if (out->state) out->state[k] = b.state;
            if (out->break_step) out->break_step[k] = b.break_step;
            if (out->g_n) out->g_n[k] = b.g_n;
            if (out->g_t) out->g_t[k] = b.g_t;
            if (out->force) {
                const bool live = w.iface_alive[b.iface] > 0;
                out->force[2 * k] = live ? b.rn / h : 0.0;
                out->force[2 * k + 1] = live ? b.rt / h : 0.0;
            }
        }
        return RCD_OK;
    });
}

RCD_API rcd_status rcd_world_get_contacts(const rcd_world* world, int32_t cap, int32_t* bodies,
                                          double* point, double* normal, double* force, double* gap,
                                          int32_t* n, char* err, size_t err_len) {
    return guarded(err, err_len, [&]() {
        rcd::check(world != nullptr, "world is NULL");
        const rcd::World& w = world->impl;
        int m = 0;
        for (const int idx : w.order) {  // in the last sweep's visiting order
            const rcd::Contact& c = w.contacts[idx];
            if (c.bond >= 0 && w.bonds[c.bond].state == RCD_BOND_INTACT) continue;
            if (m < cap) {
                if (bodies) {
                    bodies[2 * m] = c.a;
                    bodies[2 * m + 1] = c.b;
                }
                if (point) {
                    point[2 * m] = c.p.x();
                    point[2 * m + 1] = c.p.y();
                }
                if (normal) {
                    normal[2 * m] = c.n.x();
                    normal[2 * m + 1] = c.n.y();
                }
                if (force) {
                    force[2 * m] = c.rn / w.cfg.h;
                    force[2 * m + 1] = c.rt / w.cfg.h;
                }
                if (gap) gap[m] = c.gap;
            }
            ++m;
        }
        if (n) *n = m;
        return RCD_OK;
    });
}

RCD_API int64_t rcd_world_step_count(const rcd_world* world) { return world ? world->impl.step : -1; }
RCD_API double rcd_world_time(const rcd_world* world) { return world ? world->impl.time : 0.0; }

// ---- FCLIB export: the last step's local problem (docs/fclib.md) ---------
// Reads only; the rows are this step's Contact records in visiting order.
RCD_API rcd_status rcd_world_get_problem(const rcd_world* world, int32_t cap, const rcd_problem_rows* rows,
                                         double* inv_mass, double* v_free, int32_t* n, char* err,
                                         size_t err_len) {
    return guarded(err, err_len, [&]() {
        rcd::check(world != nullptr, "world is NULL");
        rcd::check(cap >= 0, "cap must be >= 0");
        const rcd::World& w = world->impl;
        rcd::check(w.step > 0 && w.free_state.size() == w.state.size(),
                   "no step has been done yet: the world has no local problem");
        const int m = static_cast<int>(w.contacts.size());
        const int nw = std::min(m, static_cast<int>(cap));
        for (int k = 0; rows && k < nw; ++k) {
            const rcd::Contact& c = w.contacts[w.order[k]];
            if (rows->bodies) {
                rows->bodies[2 * k] = c.a;
                rows->bodies[2 * k + 1] = c.b;
            }
            if (rows->kind) {
                // the law of that step: a point that broke at its end (break_step
                // = the step's index, w.step - 1) was still solved as a bond
                bool intact = false;
                if (c.bond >= 0) {
                    const rcd::BondPoint& bp = w.bonds[c.bond];
                    intact = bp.state == RCD_BOND_INTACT || bp.break_step == w.step - 1;
                }
                rows->kind[k] = intact ? RCD_ROW_BOND : RCD_ROW_FRICTIONAL;
            }
            if (rows->bond) rows->bond[k] = c.bond;
            if (rows->jac) {
                double* j = rows->jac + 8 * static_cast<size_t>(k);
                j[0] = c.n.x();
                j[1] = c.n.y();
                j[2] = c.t.x();
                j[3] = c.t.y();
                j[4] = c.cna;
                j[5] = c.cta;
                j[6] = c.cnb;
                j[7] = c.ctb;
            }
            if (rows->law) {
                rows->law[3 * k] = c.A;
                rows->law[3 * k + 1] = c.T0;
                rows->law[3 * k + 2] = c.muT;
            }
            if (rows->target) {
                rows->target[2 * k] = c.bn;
                rows->target[2 * k + 1] = c.bt;
            }
            if (rows->impulse) {
                rows->impulse[2 * k] = c.rn;
                rows->impulse[2 * k + 1] = c.rt;
            }
            if (rows->start) {
                rows->start[2 * k] = c.rn0;
                rows->start[2 * k + 1] = c.rt0;
            }
            if (rows->wdiag) {
                rows->wdiag[3 * k] = c.wnn;
                rows->wdiag[3 * k + 1] = c.wnt;
                rows->wdiag[3 * k + 2] = c.wtt;
            }
        }
        for (size_t i = 0; i < w.state.size(); ++i) {
            const rcd::BodyState& s = w.state[i];  // the inverse mass never changes
            const rcd::BodyState& f = w.free_state[i];
            if (inv_mass) {
                inv_mass[4 * i] = s.axx;
                inv_mass[4 * i + 1] = s.axy;
                inv_mass[4 * i + 2] = s.ayy;
                inv_mass[4 * i + 3] = s.inv_i;
            }
            if (v_free) {
                v_free[3 * i] = f.v.x();
                v_free[3 * i + 1] = f.v.y();
                v_free[3 * i + 2] = f.w;
            }
        }
        if (n) *n = m;
        return RCD_OK;
    });
}
// ---- end of the FCLIB export block ------------------------------------------

}  // extern "C"
