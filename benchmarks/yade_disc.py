"""A cohesive-sphere Brazilian disc in YADE, the DEM counterpart of rockcd's default test.

Run with Debian's YADE (2023.02a), one thread, no GUI:

    yade -n -j1 -x benchmarks/yade_disc.py --n 300 [--vel-factor 0.2] [--drop 0.2]

It prints one JSON line (prefixed "YADE_DISC_JSON ") with the peak force,
particles, bonds, steps and wall times. This file runs inside YADE's own
Python (the names Sphere, O, CohFrictMat, ... come from `yade`), not in
rockcd's venv; benchmarks/peer_yade.py drives it. See docs/peers.md.

The model
- A single layer of equal spheres (radius r) on a triangular lattice,
  clipped to a disc of diameter d = 1 m in the x-y plane; each sphere may
  only move in x, y and rotate about z (blockedDOFs 'zXY'), so the test is
  2D, of thickness t = 2 r. The lattice spacing is 2 r, so neighbours touch
  exactly at the start (no initial force) and every touching pair becomes
  a bond. The lattice is regular, like the interior of a centroidal
  Voronoi disc; the spacing is chosen for the first count >= --n.
- CohFrictMat + Ip2_CohFrictMat_CohFrictMat_CohFrictPhys +
  Law2_ScGeom6D_CohFrictPhys_CohesionMoment: YADE's standard cohesive
  frictional contact (linear springs k_n = E r, k_s = nu k_n, brittle
  bonds with a tensile and a shear strength, and a rolling/twisting moment
  while bonded), Coulomb friction once broken.
- Bond strength. rockcd's bond between two cells of a hexagonal (CVT-like)
  cell pattern of spacing a has an edge a/sqrt(3) long and carries
  C_n a/sqrt(3) per metre; over the layer thickness t = a that is
  C_n a^2/sqrt(3). YADE's tensile bond strength is normalCohesion *
  min(r1, r2)^2 (checked on the first bond and reported), so
  normalCohesion = C_n a^2/sqrt(3)/r^2 = 4 C_n/sqrt(3); the same for shear.
- Two rigid platens (boxes, friction mu, no bond) touch the top and bottom
  spheres; the bottom is fixed, the top moves down at a constant velocity
  v = vel_factor * c * C_n / E, c = sqrt(E/rho) the P-wave speed: the
  strain the platen adds while a wave crosses the disc is vel_factor times
  the strain scale of failure, C_n/E. The steps to failure then do not
  depend on E: they are P d / (vel_factor r safety), P the platen travel
  at the peak in units of d C_n/E (P is about 6 here). docs/peers.md gives the
  check: the peak against halving and doubling v.
- dt = 0.5 PWaveTimeStep(), local (Cundall) damping 0.2, no gravity.
- The run stops when the platen force has fallen below --drop (default
  0.2) times its peak, after the peak, or when the platen travel exceeds
  --max-travel d (then "stopped": "travel"). At 0.2 the disc has split
  ("largest_fragment", the largest bonded group over all spheres, is about
  0.6 at 1,000 spheres); at 0.5 it has not yet (0.97). Later the platens
  would crush the halves and the force would rise again.
"""

import argparse
import json
import math
import sys
import time

from yade import O
from yade import utils
from yade.wrapper import (Bo1_Box_Aabb, Bo1_Sphere_Aabb, CohFrictMat, ForceResetter, Ig2_Box_Sphere_ScGeom6D,
                          Ig2_Sphere_Sphere_ScGeom6D, InsertionSortCollider, InteractionLoop,
                          Ip2_CohFrictMat_CohFrictMat_CohFrictPhys, Law2_ScGeom6D_CohFrictPhys_CohesionMoment,
                          NewtonIntegrator, PyRunner)


def parse(argv):
    ap = argparse.ArgumentParser(prog="yade_disc.py")
    ap.add_argument("--n", type=int, default=300, help="target particle count (the lattice gives about this)")
    ap.add_argument("--diameter", type=float, default=1.0, help="disc diameter d [m]")
    ap.add_argument("--cn", type=float, default=1e4, help="rockcd's C_n = C_t [Pa] that the bonds are scaled to")
    ap.add_argument("--young", type=float, default=1e8, help="sphere Young's modulus E [Pa] (k_n = E r)")
    ap.add_argument("--poisson", type=float, default=0.3, help="k_s / k_n")
    ap.add_argument("--density", type=float, default=2700.0)
    ap.add_argument("--mu", type=float, default=0.5, help="friction coefficient (spheres and platens)")
    ap.add_argument("--vel-factor", type=float, default=0.2,
                    help="platen speed in units of c * C_n / E (c = sqrt(E/rho))")
    ap.add_argument("--damping", type=float, default=0.2, help="NewtonIntegrator local damping")
    ap.add_argument("--safety", type=float, default=0.5, help="dt = safety * PWaveTimeStep()")
    ap.add_argument("--drop", type=float, default=0.2, help="stop when F < drop * F_peak after the peak")
    ap.add_argument("--max-travel", type=float, default=0.05,
                    help="stop anyway when the platen travel exceeds this fraction of d")
    ap.add_argument("--check-every", type=int, default=20, help="iterations between force checks")
    args = ap.parse_args(argv)
    for name in ("n", "diameter", "cn", "young", "density", "vel_factor", "safety", "check_every"):
        if getattr(args, name) <= 0:
            ap.error(f"--{name.replace('_', '-')} must be > 0, got {getattr(args, name)}")
    if not 0 < args.drop < 1:
        ap.error(f"--drop must be in (0, 1), got {args.drop}")
    if args.max_travel <= 0:
        ap.error(f"--max-travel must be > 0, got {args.max_travel}")
    return args


def lattice(n_target, diameter):
    """Centres of a triangular lattice inside the disc, spacing a chosen for ~n_target points."""
    R = diameter / 2
    a = math.sqrt(math.pi * R * R / (n_target * math.sqrt(3) / 2))
    # shrink the spacing a little until the count reaches the target (the rim loses points)
    for _ in range(200):
        r = a / 2
        pts = []
        rows = int(R / (a * math.sqrt(3) / 2)) + 2
        for j in range(-rows, rows + 1):
            y = j * a * math.sqrt(3) / 2
            off = 0.5 * a if j % 2 else 0.0
            cols = int(R / a) + 2
            for i in range(-cols, cols + 1):
                x = i * a + off
                if math.hypot(x, y) <= R - r + 1e-12:
                    pts.append((x, y))
        if len(pts) >= n_target:
            return pts, r
        a *= 0.995
    return pts, r


def largest_group(ids, pairs):
    """Size of the largest set of spheres held together by intact bonds (union-find)."""
    parent = {i: i for i in ids}

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in pairs:
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[ra] = rb
    sizes = {}
    for i in ids:
        r = root(i)
        sizes[r] = sizes.get(r, 0) + 1
    return max(sizes.values()) if sizes else 0


def main(argv):
    args = parse(argv)
    t_setup = time.perf_counter()
    pts, r = lattice(args.n, args.diameter)
    a = 2 * r
    coh = 4 * args.cn / math.sqrt(3)  # see the module docstring
    mat = O.materials.append(CohFrictMat(
        young=args.young, poisson=args.poisson, density=args.density, frictionAngle=math.atan(args.mu),
        isCohesive=True, normalCohesion=coh, shearCohesion=coh, momentRotationLaw=True, fragile=True,
        label="rock"))
    wall = O.materials.append(CohFrictMat(
        young=args.young, poisson=args.poisson, density=args.density, frictionAngle=math.atan(args.mu),
        isCohesive=False, momentRotationLaw=False, label="platen"))
    ids = []
    for (x, y) in pts:
        b = utils.sphere((x, y, 0.0), r, material=mat)
        b.state.blockedDOFs = "zXY"
        ids.append(O.bodies.append(b))
    ytop = max(y for _, y in pts) + r
    ybot = min(y for _, y in pts) - r
    half = 0.1 * args.diameter
    L = 0.6 * args.diameter
    top = O.bodies.append(utils.box((0, ytop + half, 0), (L, half, 2 * r), fixed=True, material=wall))
    bot = O.bodies.append(utils.box((0, ybot - half, 0), (L, half, 2 * r), fixed=True, material=wall))

    c = math.sqrt(args.young / args.density)
    v = args.vel_factor * c * args.cn / args.young
    bo1s = Bo1_Sphere_Aabb(aabbEnlargeFactor=1.01)
    ig2ss = Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=1.01)
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([bo1s, Bo1_Box_Aabb()]),
        InteractionLoop(
            [ig2ss, Ig2_Box_Sphere_ScGeom6D()],
            [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False,
                                                      label="ip2")],
            [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True, label="law")]),
        NewtonIntegrator(damping=args.damping),
        PyRunner(command="check()", iterPeriod=args.check_every, label="checker"),
    ]
    O.dt = args.safety * utils.PWaveTimeStep()

    # one step to create the bonds, then detect only touching pairs
    O.step()
    ig2ss.interactionDetectionFactor = 1.0
    bo1s.aabbEnlargeFactor = 1.0
    bonds = [i for i in O.interactions if i.isReal and i.id1 in set(ids) and i.id2 in set(ids)
             and getattr(i.phys, "cohesionBroken", True) is False]
    n_bonds0 = len(bonds)
    adh = bonds[0].phys.normalAdhesion if bonds else float("nan")
    # the bond strength YADE gave, against the one asked (C_n a^2 / sqrt 3 per bond)
    adh_ratio = adh / (args.cn * a * a / math.sqrt(3))

    state = {"peak": 0.0, "peak_travel": 0.0, "stopped": None, "peak_iter": 0}
    y_top0 = O.bodies[top].state.pos[1]
    O.bodies[top].state.vel = (0, -v, 0)

    def force():
        # platen reaction (compressive positive), mean of the two platens
        return 0.5 * (O.forces.f(top)[1] - O.forces.f(bot)[1])

    def check():
        F = force()
        travel = y_top0 - O.bodies[top].state.pos[1]
        if F > state["peak"]:
            state.update(peak=F, peak_travel=travel, peak_iter=O.iter)
        elif state["peak"] > 0 and F < args.drop * state["peak"]:
            state["stopped"] = "drop"
            O.pause()
        if travel > args.max_travel * args.diameter:
            state["stopped"] = "travel"
            O.pause()

    import builtins
    builtins.check = check  # PyRunner evaluates its command in yade's global namespace
    t_setup = time.perf_counter() - t_setup

    t0 = time.perf_counter()
    O.run()
    O.wait()
    wall = time.perf_counter() - t0

    t = 2 * r
    F_line = state["peak"] / t  # per metre of thickness, as rockcd reports
    idset = set(ids)
    intact = [(i.id1, i.id2) for i in O.interactions if i.isReal and i.id1 in idset and i.id2 in idset
              and getattr(i.phys, "cohesionBroken", True) is False]
    left = len(intact)
    largest = largest_group(ids, intact) / len(ids)
    out = {
        "code": "yade", "version": O.version if hasattr(O, "version") else None,
        "particles": len(ids), "radius": r, "bonds": n_bonds0, "bonds_left": left, "largest_fragment": round(largest, 3),
        "adhesion_ratio": round(adh_ratio, 4),
        "velocity": v, "vel_factor": args.vel_factor, "dt": O.dt, "steps": O.iter,
        "peak_iter": state["peak_iter"], "peak_travel": state["peak_travel"],
        "F_peak_N": state["peak"], "F_c": F_line, "sigma_c_over_Cn": 2 * F_line / (math.pi * args.diameter * args.cn),
        "stopped": state["stopped"], "setup_s": round(t_setup, 3), "wall_s": round(wall, 3),
    }
    print("YADE_DISC_JSON " + json.dumps(out), flush=True)


main(sys.argv[1:])
