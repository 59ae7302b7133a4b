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
// Bonds (docs/model.md §2): while a point is at its tensile limit its opening
// accumulates, g_n += h u_n^theta; at its shear limit its slip accumulates,
// g_t += h |u_t^theta|. The point breaks when g_n >= delta_c (traction) or
// g_t >= delta_c (shear), whichever first, and then behaves as a frictional
// contact. Under the linear law (settings.softening) a step's limits are
// C_n s (1 - g_n / 2 delta_c) and C_t s (1 - g_t / 2 delta_c), from the
// opening and slip at the step's start, and the point breaks at 2 delta_c:
// the same energy C delta_c s as the rectangular law's. An interface whose two points are broken is retired and its cell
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

#ifdef ROCKCD_OPENMP
#include <omp.h>
#endif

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

#include "nsgs.h"
#include "world.h"

namespace rcd {

// ---------------------------------------------------------------------------
// validation and construction

namespace {

bool finite(double x) { return std::isfinite(x); }

std::string at(const char* what, int i) { return std::string(what) + "[" + std::to_string(i) + "]"; }

}  // namespace

void validate_settings(const rcd_settings& s) {
    check(finite(s.h) && s.h > 0.0, "settings.h must be a finite time step > 0 s");
    check(finite(s.theta) && s.theta >= 0.5 && s.theta <= 1.0, "settings.theta must lie in [0.5, 1]");
    check_nsgs_settings(NsgsSettings{s.tol, s.max_sweeps, s.min_sweeps, s.acceleration});
    check(s.order == RCD_ORDER_INTERLEAVE || s.order == RCD_ORDER_BANDED,
          "settings.order must be 0 (interleave) or 1 (banded), got " + std::to_string(s.order));
    check(s.warm_start >= RCD_WARM_NONE && s.warm_start <= RCD_WARM_EXTRAPOLATED,
          "settings.warm_start must be 0 (none), 1 (previous) or 2 (extrapolated), got " + std::to_string(s.warm_start));
    check(finite(s.gravity[0]) && finite(s.gravity[1]), "settings.gravity must be finite");
    check(finite(s.mu) && s.mu >= 0.0, "settings.mu must be >= 0");
    check(finite(s.mu_wall) && s.mu_wall >= 0.0, "settings.mu_wall must be >= 0");
    check(finite(s.cn) && s.cn >= 0.0, "settings.cn (normal cohesion) must be >= 0 Pa");
    check(finite(s.ct) && s.ct >= 0.0, "settings.ct (tangential cohesion) must be >= 0 Pa");
    check(finite(s.delta_c) && s.delta_c > 0.0, "settings.delta_c must be > 0 m");
    check(s.softening == RCD_SOFTEN_RECTANGULAR || s.softening == RCD_SOFTEN_LINEAR,
          "settings.softening must be 0 (rectangular) or 1 (linear), got " + std::to_string(s.softening));
    check(finite(s.alert) && s.alert >= 0.0, "settings.alert must be >= 0 m");
    check(finite(s.gap_correction) && s.gap_correction >= 0.0 && s.gap_correction <= 1.0,
          "settings.gap_correction must lie in [0, 1]");
    check(s.drive_mode == RCD_DRIVE_FORCE || s.drive_mode == RCD_DRIVE_VELOCITY,
          "settings.drive_mode must be 0 (force) or 1 (velocity)");
    check(finite(s.drive_rate), "settings.drive_rate must be finite");
    check(finite(s.drive_ramp) && s.drive_ramp >= 0.0, "settings.drive_ramp must be >= 0 s");
    check(finite(s.drive_start) && s.drive_start >= 0.0, "settings.drive_start must be >= 0 s");
    check(finite(s.drive_dir[0]) && finite(s.drive_dir[1]) &&
              std::hypot(s.drive_dir[0], s.drive_dir[1]) > 0.0,
          "settings.drive_dir must be a finite non-zero vector");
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
    w.radius.assign(n, 0.0);
    for (int i = 0; i < n; ++i) {
        const Body& b = w.bodies[i];
        double size = 0.0;
        for (int k = 0; k < b.nv; ++k) {
            const double x = sc.verts[2 * (b.v0 + k)], y = sc.verts[2 * (b.v0 + k) + 1];
            check(finite(x) && finite(y), at("polygon", i) + " has a non-finite vertex");
            w.local_verts[b.v0 + k] = Vec2(x, y);
            size = std::max(size, std::sqrt(x * x + y * y));
        }
        w.radius[i] = size;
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
    for (int i = 0; i < n; ++i)
        if (w.bodies[i].kind == RCD_BODY_FREE)
            w.weight_along_drive += w.bodies[i].mass * Vec2(cfg.gravity[0], cfg.gravity[1]).dot(w.drive_dir);
    w.movable.resize(n);
    for (int i = 0; i < n; ++i) w.movable[i] = w.bodies[i].kind != RCD_BODY_FIXED;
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
        double cA, sA;
        cos_sin(A.phi, cA, sA);
        ca = A.x + rot(cA, sA, ca / A.nv);
        if (nrm.dot(0.5 * (p0 + p1) - ca) < 0.0) nrm = -nrm;
        auto to_local = [](const Body& B_, const Vec2& p) {
            double c, s;
            cos_sin(B_.phi, c, s);
            return rot(c, -s, p - B_.x);
        };
        auto dir_local = [](const Body& B_, const Vec2& d) {
            double c, s;
            cos_sin(B_.phi, c, s);
            return rot(c, -s, d);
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
    rcd::World impl;        // what persists between steps
    rcd::StepContext last;  // the last step's context: its rows, read by get_contacts and get_problem
};

namespace {

using rcd::guarded;
using rcd::write_err;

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
    s.tol = 1.5e-5;
    s.max_sweeps = 5000;
    s.min_sweeps = 1;
    s.acceleration = RCD_ACCEL_MOMENTUM;  // measured: 5.6x fewer sweeps than plain NSGS on the default case (docs/solver.md)
    s.warm_start = RCD_WARM_EXTRAPOLATED;  // measured: 40 % fewer sweeps before the peak, the same F_c
    s.shuffle = 0;
    s.seed = 0;
    s.order = RCD_ORDER_INTERLEAVE;
    s.gravity[0] = 0.0;
    s.gravity[1] = 0.0;
    s.mu = 0.5;
    s.mu_wall = 0.5;
    s.cn = 1e4;
    s.ct = 1e4;
    s.delta_c = 0.01;
    s.mohr_coulomb = 0;
    s.softening = RCD_SOFTEN_RECTANGULAR;
    s.alert = 1e-3;
    s.gap_correction = 0.2;
    s.drive_mode = RCD_DRIVE_FORCE;
    s.drive_rate = 0.0;
    s.drive_ramp = 0.0;
    s.drive_dir[0] = 0.0;
    s.drive_dir[1] = -1.0;
    s.drive_start = 0.0;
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
        out = new rcd_world{std::move(*w), rcd::StepContext{}};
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

RCD_API rcd_status rcd_world_set_threads(rcd_world* world, int32_t threads, char* err, size_t err_len) {
    return guarded(err, err_len, [&]() {
        rcd::check(world != nullptr, "world is NULL");
        rcd::check(threads >= 1, "threads must be >= 1, got " + std::to_string(threads));
        world->impl.threads = threads;
        return RCD_OK;
    });
}

RCD_API int32_t rcd_max_threads(void) {
#ifdef ROCKCD_OPENMP
    return omp_get_num_procs();
#else
    return 1;
#endif
}

RCD_API rcd_status rcd_world_advance(rcd_world* world, int32_t n_steps, rcd_step_stats* stats, double* series,
                                     int32_t series_cap, int32_t* n_rows, int32_t* n_done, char* err,
                                     size_t err_len) {
    return guarded(err, err_len, [&]() {
        rcd::check(world != nullptr, "world is NULL");
        rcd::check(n_steps >= 0, "n_steps must be >= 0");
        rcd::check(series_cap >= 0 && (series_cap == 0 || series != nullptr), "series buffer is NULL");
        rcd::World& w = world->impl;
        rcd::StepContext& ctx = world->last;
        int rows = 0, done = 0;
        rcd_status st = RCD_OK;
        for (int k = 0; k < n_steps; ++k) {
            rcd_step_stats s{};
            if (!w.do_step(ctx, s)) {
                const std::string why =
                    !ctx.failure.empty() ? ctx.failure
                                       : "the solution diverged at step " + std::to_string(w.step + 1) +
                                             ": a velocity or the kinetic energy is no longer finite; the time "
                                             "step or the loading rate is too large for this scene";
                write_err(err, err_len, why.c_str());
                st = RCD_NUMERICAL_ERROR;
                break;
            }
            if (stats) stats[k] = s;
            ++done;
            if (rows < series_cap) w.record(ctx, series + static_cast<size_t>(rows++) * RCD_N_COLUMNS);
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
        const rcd::StepContext& last = world->last;
        int m = 0;
        for (const int idx : last.order) {  // in the last sweep's visiting order
            const rcd::Contact& c = last.contacts[idx];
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
        const rcd::StepContext& last = world->last;
        rcd::check(w.step > 0 && last.free_state.size() == w.state.size(),
                   "no step has been done yet: the world has no local problem");
        const int m = static_cast<int>(last.contacts.size());
        const int nw = std::min(m, static_cast<int>(cap));
        for (int k = 0; rows && k < nw; ++k) {
            const rcd::Contact& c = last.contacts[last.order[k]];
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
            const rcd::BodyState& f = last.free_state[i];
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
