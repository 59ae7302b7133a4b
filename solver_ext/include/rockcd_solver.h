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
 *   a seeded generator when settings.shuffle is set. Same inputs, same
 *   outputs, bit for bit.
 *
 * Physics (see the derivation at the top of solver.cpp and docs/solver.md):
 * Moreau–Jean theta-method, nonsmooth Gauss–Seidel with exact 2x2 local
 * solves, bonded-cell law (tension cut-off C_n s, Tresca C_t s, rectangular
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
#define RCD_ABI_VERSION 1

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
    RCD_DRIVE_FORCE = 0,   /* force ramp: F(t) = drive_rate * t along drive_dir */
    RCD_DRIVE_VELOCITY = 1 /* velocity: v(t) = drive_rate * min(1, t / drive_ramp) */
} rcd_drive_mode;

/* Bond state of one contact point (rcd_get_bonds, state[]). */
typedef enum rcd_bond_state {
    RCD_BOND_INTACT = 0,
    RCD_BOND_BROKEN_TRACTION = 1, /* g_n reached delta_c first */
    RCD_BOND_BROKEN_SHEAR = 2     /* g_t reached delta_c first */
} rcd_bond_state;

/* Solver and material settings. Get defaults from rcd_default_settings(). */
typedef struct rcd_settings {
    double h;            /* time step [s] */
    double theta;        /* Moreau–Jean theta, in [0.5, 1] */
    double tol;          /* NSGS tolerance on the Quad norm [-] */
    int32_t max_sweeps;  /* cap on NSGS sweeps per step */
    int32_t min_sweeps;  /* sweeps always done before testing convergence */
    double omega;        /* relaxation, in (0, 2); 1 = plain Gauss–Seidel */
    int32_t warm_start;  /* 1: start each step from the previous impulses;
                            2: from their linear extrapolation (bond points) */
    int32_t jacobi;      /* 1: Jacobi sweep (all local solves from the same
                            velocities) instead of Gauss–Seidel; for studies */
    int32_t shuffle;     /* 1: visit contacts in a seeded random order each step */
    uint32_t seed;       /* seed of that order */
    double gravity[2];   /* [m/s^2] */
    double mu;           /* Coulomb friction between cells [-] */
    double mu_wall;      /* Coulomb friction with fixed and driven bodies [-] */
    double cn;           /* normal (tensile) cohesion C_n [Pa = N/m^2] */
    double ct;           /* tangential cohesion C_t [Pa] */
    double delta_c;      /* debonding distance [m] */
    int32_t mohr_coulomb;/* 1: intact-bond shear limit C_t s + mu*max(r_n,0)/h */
    double alert;        /* contact detection distance [m] */
    double gap_correction; /* fraction of a penetration removed per step [-] */
    int32_t drive_mode;  /* rcd_drive_mode */
    double drive_rate;   /* force mode [N/m/s]; velocity mode [m/s] */
    double drive_ramp;   /* velocity mode: time to reach full speed [s] */
    double drive_dir[2]; /* unit vector of the driven body's motion (0,-1) */
    int32_t record_every;/* a series row every this many steps (>= 1) */
    int32_t symmetric;   /* 1: alternate forward and backward sweeps */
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

/* Defaults of MODEL.md (paper values where it gives them). */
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
 * series: [series_cap x RCD_N_COLUMNS] rows recorded every record_every
 *         steps (global step count), row-major; *n_rows receives the count.
 * stop_speed: if > 0, stop early after the first step whose driven-body
 *         speed along drive_dir exceeds it (*n_done tells how many steps ran).
 * On RCD_NUMERICAL_ERROR the world is left at the last good step. */
RCD_API rcd_status rcd_world_advance(rcd_world* world, int32_t n_steps, double stop_speed,
                                     rcd_step_stats* stats, double* series, int32_t series_cap,
                                     int32_t* n_rows, int32_t* n_done, char* err, size_t err_len);

/* Change the NSGS tolerance and sweep cap from the next step on (e.g. after
 * failure, where less accuracy is needed). Validated like rcd_settings. */
RCD_API rcd_status rcd_world_set_solver(rcd_world* world, double tol, int32_t max_sweeps,
                                        char* err, size_t err_len);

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

#ifdef __cplusplus
}
#endif

#endif /* ROCKCD_SOLVER_H */
