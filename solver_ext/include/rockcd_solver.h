/*
 * rockcd_solver.h: the whole C surface of rockcd's contact-dynamics solver.
 *
 * Design
 * ------
 * - Plain C: functions, plain structs, flat arrays of doubles and int32.
 *   Eigen and STL types stay inside the library. Every array below states its
 *   shape and units. Forces are per metre of thickness (2D, t = 1 m).
 * - Python validates, coerces and allocates; the library fills arrays the
 *   caller owns. The library keeps no pointer to caller memory after a call
 *   returns: rcd_world_create copies what it needs.
 * - Errors never unwind: every function that can fail returns an rcd_status
 *   and writes a NUL-terminated message into the caller's buffer
 *   (err, err_len). C++ exceptions are caught at this edge.
 * - Diagnostics are data: per-step sweeps, residual and convergence go into
 *   rcd_step_stats arrays; nothing is printed.
 * - Deterministic: contacts are visited in a fixed order (bond points in
 *   input order, then new contacts sorted by body pair and feature, the list
 *   then interleaved as 0, m, 1, m+1, ... with m its half, so that
 *   consecutive local solves rarely share a body), or in an order shuffled by
 *   a seeded generator when settings.shuffle is set (Fisher–Yates on
 *   splitmix64, written out in the library), or by bands of the disc
 *   (settings.order, rcd_order). Same inputs, same outputs, bit for bit, on
 *   any thread count.
 *
 * Physics (see the derivation at the top of solver.cpp and docs/solver.md):
 * Moreau–Jean theta-method, nonsmooth Gauss–Seidel with exact 2x2 local
 * solves (plain, or with Nesterov momentum: settings.acceleration),
 * bonded-cell law (tension cut-off C_n s, Tresca C_t s, rectangular
 * debonding to delta_c), Signorini–Coulomb for broken bonds, walls and new
 * contacts between cells.
 */
#ifndef ROCKCD_SOLVER_H
#define ROCKCD_SOLVER_H

#include <stddef.h>
#include <stdint.h>

#if defined(_WIN32)
#define RCD_API __declspec(dllexport)
#else
#define RCD_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped whenever a struct layout or a signature below changes; the ctypes
 * binding refuses a library whose version differs from its own. */
#define RCD_ABI_VERSION 9

typedef enum rcd_status {
    RCD_OK = 0,
    RCD_INVALID_ARGUMENT = 1, /* bad sizes, NaN/inf, non-convex polygon ... */
    RCD_NUMERICAL_ERROR = 2,  /* NaN appeared during a step */
    RCD_INTERNAL_ERROR = 3    /* an unexpected C++ exception (bug) */
} rcd_status;

typedef enum rcd_body_kind {
    RCD_BODY_FREE = 0,   /* 3 dof: x, y, rotation */
    RCD_BODY_FIXED = 1,  /* never moves (bottom platen) */
    RCD_BODY_DRIVEN = 2  /* moves along settings.drive_dir only (top platen) */
} rcd_body_kind;

typedef enum rcd_drive_mode {
    RCD_DRIVE_FORCE = 0,   /* force ramp: F(t) = drive_rate * (t - drive_start) along drive_dir */
    RCD_DRIVE_VELOCITY = 1 /* velocity: v(t) = drive_rate * min(1, (t - drive_start) / drive_ramp) */
} rcd_drive_mode;

/* Acceleration of the NSGS sweeps (rcd_settings.acceleration, rcd_local_settings.acceleration). */
typedef enum rcd_acceleration {
    RCD_ACCEL_NONE = 0,    /* plain NSGS: each sweep starts from the last one's output */
    RCD_ACCEL_MOMENTUM = 1 /* Nesterov momentum, restarted when the Quad norm grows (the default) */
} rcd_acceleration;

/* Where a step's impulses start from (rcd_settings.warm_start). */
typedef enum rcd_warm_start {
    RCD_WARM_NONE = 0,         /* zero impulses */
    RCD_WARM_PREVIOUS = 1,     /* the previous step's impulses */
    RCD_WARM_EXTRAPOLATED = 2  /* bond points: the linear extrapolation of the last two steps'
                                  impulses; other contacts: the previous step's (the default) */
} rcd_warm_start;

/* How an intact bond point's limits fall as it opens or slips (rcd_settings.softening). */
typedef enum rcd_softening {
    RCD_SOFTEN_RECTANGULAR = 0, /* the full limit until g reaches delta_c, then broken (the default) */
    RCD_SOFTEN_LINEAR = 1       /* the limit falls linearly with g, to 0 at 2 delta_c, then broken: the
                                   same energy C delta_c s to break as the rectangular law */
} rcd_softening;

/* Bond state of one contact point (rcd_get_bonds, state[]). */
typedef enum rcd_bond_state {
    RCD_BOND_INTACT = 0,
    RCD_BOND_BROKEN_TRACTION = 1, /* g_n reached the breaking opening first (delta_c, or 2 delta_c linear) */
    RCD_BOND_BROKEN_SHEAR = 2     /* g_t reached it first */
} rcd_bond_state;

/* The order of a sweep over a step's rows (settings.order).
 * INTERLEAVE: the rows (shuffled or not) visited as 0, m, 1, m+1, ...
 * BANDED: the moving bodies cut, by their height across the drive at the
 *   first step, into bands of equal count (one per 200 free cells, 2 to 8);
 *   the rows (shuffled or not) visited as: each band's rows (both bodies in
 *   it, or one in it and one that does not move), band after band; then the
 *   rows across cuts 0, 2, 4, ... (cut j lies between bands j and j + 1);
 *   then those across cuts 1, 3, ...; then the rest; each of these units
 *   interleaved like INTERLEAVE. The units of one of the first three phases
 *   share no moving body, so threads sweep them at once
 *   (rcd_world_set_threads) with the arithmetic of one thread: the results
 *   are the same bits for any thread count. */
typedef enum rcd_order {
    RCD_ORDER_INTERLEAVE = 0,
    RCD_ORDER_BANDED = 1
} rcd_order;

/* Solver and material settings. Get defaults from rcd_default_settings(). */
typedef struct rcd_settings {
    double h;            /* time step [s] */
    double theta;        /* Moreau–Jean theta, in [0.5, 1] */
    double tol;          /* NSGS tolerance on the Quad norm [-] */
    int32_t max_sweeps;  /* cap on NSGS sweeps per step, >= 1 */
    int32_t min_sweeps;  /* sweeps always done before testing convergence, in [1, max_sweeps] */
    int32_t acceleration;/* rcd_acceleration of the sweeps (RCD_ACCEL_MOMENTUM) */
    int32_t warm_start;  /* rcd_warm_start (RCD_WARM_EXTRAPOLATED) */
    int32_t shuffle;     /* 1: visit contacts in a seeded random order each step */
    uint32_t seed;       /* seed of that order */
    int32_t order;       /* rcd_order of the sweep (RCD_ORDER_INTERLEAVE) */
    double gravity[2];   /* [m/s^2] */
    double mu;           /* Coulomb friction between cells [-] */
    double mu_wall;      /* Coulomb friction with fixed and driven bodies [-] */
    double cn;           /* normal (tensile) cohesion C_n [Pa = N/m^2] */
    double ct;           /* tangential cohesion C_t [Pa] */
    double delta_c;      /* debonding distance [m] */
    int32_t mohr_coulomb;/* 1: intact-bond shear limit C_t s + mu*max(r_n,0)/h */
    int32_t softening;   /* rcd_softening of intact bonds (RCD_SOFTEN_RECTANGULAR) */
    double alert;        /* contact detection distance [m] */
    double gap_correction; /* fraction of a penetration removed per step [-] */
    int32_t drive_mode;  /* rcd_drive_mode */
    double drive_rate;   /* force mode [N/m/s]; velocity mode [m/s] */
    double drive_ramp;   /* velocity mode: time to reach full speed [s] */
    double drive_dir[2]; /* unit vector of the driven body's motion (0,-1) */
    double drive_start;  /* the drive is off (no force, the platen at rest) before this time,
                            e.g. while a sample settles under gravity [s], >= 0 */
} rcd_settings;

/* Scene description. All arrays are read during rcd_world_create only.
 * Body i's polygon is verts[vert_offset[i] .. vert_offset[i+1]) in the body
 * frame (origin at the centre of mass, angle 0), counter-clockwise, convex. */
typedef struct rcd_scene {
    int32_t n_bodies;
    const int32_t* kind;        /* [n_bodies] rcd_body_kind */
    const double* mass;         /* [n_bodies] [kg/m]; > 0 for free and driven */
    const double* inertia;      /* [n_bodies] about the centre of mass [kg m^2/m]; > 0 for free */
    const double* pose;         /* [n_bodies x 3] x [m], y [m], angle [rad] */
    const double* vel;          /* [n_bodies x 3] vx, vy [m/s], omega [rad/s] */
    const int32_t* vert_offset; /* [n_bodies + 1], vert_offset[0] = 0 */
    const double* verts;        /* [vert_offset[n_bodies] x 2] body frame [m] */
    int32_t n_bonds;            /* bonded interfaces (shared edges) */
    const int32_t* bond_bodies; /* [n_bonds x 2] i, j (free bodies, i != j) */
    const double* bond_ends;    /* [n_bonds x 4] world x0, y0, x1, y1 of the
                                   shared edge at t = 0 [m]; each end carries
                                   one contact point of share s = l/2 */
} rcd_scene;

/* One step's solver statistics. */
typedef struct rcd_step_stats {
    int32_t sweeps;    /* NSGS sweeps done */
    int32_t converged; /* 1 if error <= tol before max_sweeps */
    double error;      /* final Quad norm (see docs/solver.md) [-] */
    int32_t n_contacts;/* contact points solved this step (bond + frictional) */
    int32_t n_broken;  /* bond points that broke this step */
    double residual;   /* the platens' force balance |F_driven - F_fixed + sum m g.d|
                          at the last sweep [N/m] (0 for a quasi-static step) */
} rcd_step_stats;

/* Columns of one time-series row (rcd_world_advance, series[]). */
enum rcd_series_column {
    RCD_COL_TIME = 0,       /* t [s] */
    RCD_COL_F_APPLIED,      /* drive force along drive_dir over the step (at t - (1-theta) h) [N/m]
                               (force mode), 0 in velocity mode */
    RCD_COL_F_DRIVEN,       /* contact force on the driven body, against
                               drive_dir (reaction) [N/m] */
    RCD_COL_F_FIXED,        /* contact force on the fixed bodies along
                               drive_dir [N/m] */
    RCD_COL_DISP,           /* driven body displacement along drive_dir [m] */
    RCD_COL_VEL,            /* driven body velocity along drive_dir [m/s] */
    RCD_COL_E_N,            /* C_n delta_c sum s over points broken in traction [J/m] */
    RCD_COL_E_T,            /* C_t delta_c sum s over points broken in shear [J/m] */
    RCD_COL_W_N,            /* continuous cohesive work in opening [J/m] */
    RCD_COL_W_T,            /* continuous cohesive work in slip [J/m] */
    RCD_COL_W_FRIC,         /* work dissipated by Coulomb friction [J/m] */
    RCD_COL_KINETIC,        /* kinetic energy of free bodies [J/m] */
    RCD_COL_W_EXT,          /* work of the drive and gravity on the bodies [J/m] */
    RCD_COL_N_INTACT_BONDS, /* interfaces with at least one intact point */
    RCD_COL_N_INTACT_POINTS,/* intact bond points */
    RCD_COL_N_CONTACTS,     /* active frictional contact points (r_n > 0) */
    RCD_COL_SWEEPS,         /* sweeps of the recorded step */
    RCD_COL_ERROR,          /* Quad norm of the recorded step */
    RCD_N_COLUMNS
};

/* Bond points: two per interface, point 0 at (x0,y0), point 1 at (x1,y1). */
typedef struct rcd_bond_view {
    int32_t* state;     /* [n_bonds x 2] rcd_bond_state */
    int32_t* break_step;/* [n_bonds x 2] step index at which it broke, -1 intact */
    double* g_n;        /* [n_bonds x 2] accumulated irreversible opening [m] */
    double* g_t;        /* [n_bonds x 2] accumulated irreversible slip [m] */
    double* force;      /* [n_bonds x 2 x 2] last step's r_n/h, r_t/h [N/m] */
} rcd_bond_view;

RCD_API int32_t rcd_abi_version(void);

/* sizeof of the structs above, for the binding's check at load time:
 * which = 0 rcd_settings, 1 rcd_scene, 2 rcd_step_stats, 3 rcd_bond_view,
 * 4 rcd_problem_rows, 5 rcd_local_settings, 6 rcd_local_stats; -1 otherwise. */
RCD_API int64_t rcd_sizeof(int32_t which);

/* Defaults of docs/model.md (paper values where it gives them). */
RCD_API rcd_settings rcd_default_settings(void);

/* Copies the series column names, comma separated, into buf. */
RCD_API rcd_status rcd_series_names(char* buf, size_t buf_len);

typedef struct rcd_world rcd_world;

/* Returns NULL and writes err on invalid input. */
RCD_API rcd_world* rcd_world_create(const rcd_settings* settings, const rcd_scene* scene,
                                    char* err, size_t err_len);
RCD_API void rcd_world_destroy(rcd_world* world);

/* Advance by n_steps steps.
 * stats:  [n_steps] filled with each step's statistics (may be NULL).
 * series: [series_cap x RCD_N_COLUMNS] one row per step, row-major, for the
 *         first series_cap steps; *n_rows receives the count.
 * *n_done receives the steps done (n_steps unless a step failed).
 * On RCD_NUMERICAL_ERROR the world is left at the last good step. */
RCD_API rcd_status rcd_world_advance(rcd_world* world, int32_t n_steps, rcd_step_stats* stats, double* series,
                                     int32_t series_cap, int32_t* n_rows, int32_t* n_done, char* err,
                                     size_t err_len);

/* Change the NSGS tolerance and sweep cap from the next step on (e.g. after
 * failure, where less accuracy is needed). Validated like rcd_settings. */
RCD_API rcd_status rcd_world_set_solver(rcd_world* world, double tol, int32_t max_sweeps,
                                        char* err, size_t err_len);

/* Threads for a banded sweep (settings.order RCD_ORDER_BANDED), from the
 * next step on: threads >= 1; a library built without OpenMP, or an
 * interleaved sweep, runs on one. The thread count changes no result (see
 * rcd_order). rcd_max_threads() is 1 for a library built without OpenMP,
 * else the processors OpenMP sees. */
RCD_API rcd_status rcd_world_set_threads(rcd_world* world, int32_t threads, char* err, size_t err_len);
RCD_API int32_t rcd_max_threads(void);

/* pose, vel: [n_bodies x 3] (may be NULL). */
RCD_API rcd_status rcd_world_get_bodies(const rcd_world* world, double* pose, double* vel,
                                        char* err, size_t err_len);

RCD_API rcd_status rcd_world_get_bonds(const rcd_world* world, const rcd_bond_view* out,
                                       char* err, size_t err_len);

/* Frictional contacts of the last step (broken bond points, walls, new).
 * bodies [cap x 2] int32, point [cap x 2] world [m], normal [cap x 2] (from
 * body 0 to body 1), force [cap x 2] r_n/h, r_t/h [N/m], gap [cap] [m].
 * *n receives the number of contacts (even if it exceeds cap; only cap are
 * written). Any pointer may be NULL. */
RCD_API rcd_status rcd_world_get_contacts(const rcd_world* world, int32_t cap, int32_t* bodies,
                                          double* point, double* normal, double* force,
                                          double* gap, int32_t* n, char* err, size_t err_len);

/* Number of steps done and current time [s]. */
RCD_API int64_t rcd_world_step_count(const rcd_world* world);
RCD_API double rcd_world_time(const rcd_world* world);

/* ---------------------------------------------------------------------------
 * One step's local problem, and NSGS on an assembled Delassus matrix
 * (FCLIB export and `rockcd solve-fclib`; docs/fclib.md).
 *
 * The local problem of a step, in rockcd's variables: for every contact row c
 * (bond points and frictional contacts) the relative velocity at the end of
 * the step is
 *     u_c = (u_n, u_t) = H_c^T v+,    v+ = v_free + M^-1 sum_c H_c r_c,
 * with H_c^T v = (n.(v_b - v_a) + cnb w_b - cna w_a,  t.(v_b - v_a) + ctb w_b - cta w_a),
 * hence u = W r + H^T v_free with the Delassus operator W = H^T M^-1 H; the
 * impulse r_c acts +r on body b and -r on body a. Every row obeys the law of
 * the derivation in solver.cpp with its parameters (A, T0, mu_T) and targets
 * (b_n, b_t): Signorini-Coulomb for frictional rows (A = T0 = 0), tension
 * cut-off and Tresca for intact bond points.
 * Units: impulses per metre of thickness [N s/m]; velocities [m/s];
 * W [(m/s) / (N s/m)].
 * ------------------------------------------------------------------------- */

typedef enum rcd_row_kind {
    RCD_ROW_BOND = 0,       /* intact bond point during the step (cohesive law) */
    RCD_ROW_FRICTIONAL = 1  /* Signorini-Coulomb: broken bond point, wall, new contact */
} rcd_row_kind;

/* Output arrays of rcd_world_get_problem; any pointer may be NULL. Rows are in
 * the order the last step's sweep visited them (after the interleave or the
 * seeded shuffle), so an NSGS over the rows in this order, started from
 * start[], repeats the step's iterations. */
typedef struct rcd_problem_rows {
    int32_t* bodies;  /* [cap x 2] a, b */
    int32_t* kind;    /* [cap] rcd_row_kind (the law used in that step: a bond
                         point that broke at the end of the step is a bond row) */
    int32_t* bond;    /* [cap] bond point index (2 k + end, as rcd_world_get_bonds),
                         -1 for a detected contact */
    double* jac;      /* [cap x 8] n_x, n_y, t_x, t_y [-] (n from a to b, t = perp(n)),
                         cna, cta, cnb, ctb [m] (r x n, r x t, r from each body's
                         centre of mass to the contact point) */
    double* law;      /* [cap x 3] A [N s/m] (tension cut-off: r_n >= -A),
                         T0 [N s/m] (Tresca part), mu_T [-]: |r_t| <= T0 + mu_T max(r_n, 0) */
    double* target;   /* [cap x 2] b_n, b_t [m/s]: velocity targets of the law */
    double* impulse;  /* [cap x 2] r_n, r_t found by the step [N s/m] */
    double* start;    /* [cap x 2] r_n, r_t the sweep started from (warm start) [N s/m] */
    double* wdiag;    /* [cap x 3] w_nn, w_nt, w_tt: the row's diagonal block of W
                         as the local solve used it (with its 1e-12 relative
                         diagonal shift) [(m/s)/(N s/m)] */
} rcd_problem_rows;

/* The last step's local problem.
 * rows: filled for the first min(cap, n) rows; *n receives the row count
 *       (bond points and frictional contacts), even if it exceeds cap.
 * inv_mass: [n_bodies x 4] axx, axy, ayy [m/kg per m of thickness: 1/(kg/m)],
 *       inv_i [1/(kg m^2/m)]: each body's M^-1 (zero for fixed bodies and a
 *       velocity-driven platen; d d^T / m for a force-driven one). May be NULL.
 * v_free: [n_bodies x 3] vx, vy [m/s], omega [rad/s]: v- + h M^-1 f of the
 *       last step (a velocity-driven platen at its prescribed speed). May be NULL.
 * RCD_INVALID_ARGUMENT before the first step. After RCD_NUMERICAL_ERROR the
 * rows are those of the failed step. */
RCD_API rcd_status rcd_world_get_problem(const rcd_world* world, int32_t cap, const rcd_problem_rows* rows,
                                         double* inv_mass, double* v_free, int32_t* n, char* err,
                                         size_t err_len);

/* The NSGS settings of rcd_solve_local_problem: rcd_settings' own, checked the same way. */
typedef struct rcd_local_settings {
    double tol;          /* tolerance on the Quad norm [-], > 0 */
    int32_t max_sweeps;  /* >= 1 */
    int32_t min_sweeps;  /* in [1, max_sweeps] */
    int32_t acceleration;/* rcd_acceleration: the same rule as a run's */
} rcd_local_settings;

typedef struct rcd_local_stats {
    int32_t sweeps;     /* sweeps done */
    int32_t converged;  /* 1 if error <= tol */
    double error;       /* final Quad norm sqrt(sum dr.W_cc dr / sum r.W_cc r) [-] */
} rcd_local_stats;

/* NSGS on an assembled problem  u = W r + q,  contacts visited in order
 * 0 .. n_contacts-1, each solved exactly by the same 2x2 local solve as the
 * body-based sweep (with the same 1e-12 relative diagonal shift of W_cc,
 * which acts as a proximal term and leaves the solution unchanged), the same
 * Quad norm and, with settings.acceleration RCD_ACCEL_MOMENTUM, the same
 * momentum and restart rule as a run's (one NSGS driver serves both), so that
 * a step exported from a run repeats its iterations with the run's settings.
 * n_contacts: nc >= 0; W is 2nc x 2nc, rows 2c (normal) and 2c+1 (tangent).
 * row_ptr [2nc + 1], col_idx [row_ptr[2nc]], values [row_ptr[2nc]]: W in CSR
 *   (duplicates are summed; W_cc must be symmetric positive definite).
 * q [2nc]: [m/s].
 * law [nc x 3] A, T0, mu_T and target [nc x 2] b_n, b_t: the rockcd law of
 *   each contact (see rcd_problem_rows); if law is NULL every contact is
 *   Signorini-Coulomb (A = T0 = 0) with mu_T = mu[c] (mu [nc], then required);
 *   if target is NULL, b = 0 (FCLIB: targets folded into q).
 * r [2nc]: in: the starting impulses; out: the result [N s/m].
 * u [2nc]: out, W r + q at the result (may be NULL).
 * stats: out (may be NULL). Not converging is not an error (see stats). */
RCD_API rcd_status rcd_solve_local_problem(int32_t n_contacts, const int32_t* row_ptr, const int32_t* col_idx,
                                           const double* values, const double* q, const double* law,
                                           const double* target, const double* mu,
                                           const rcd_local_settings* settings, double* r, double* u,
                                           rcd_local_stats* stats, char* err, size_t err_len);

#ifdef __cplusplus
}
#endif

#endif /* ROCKCD_SOLVER_H */
