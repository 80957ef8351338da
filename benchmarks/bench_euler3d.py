"""ms per orbit at 964 n: the 3D kernel against the planar kernel and heyoka.py, in one process.

* ``euler3d.aphelion_section_3d``: quaternion + body rates in the eccentric anomaly
  (DOP853), from the paper's Fig. 8 start, at its default tolerances;
* ``planar.aphelion_section``: the planar model at 964 n (the cost of the third
  dimension);
* heyoka.py ``taylor_adaptive`` (compact_mode=False), an independent formulation in
  M = n t with a rotation matrix (9) and the body rates (3) and heyoka's Kepler solve,
  at the loosest of a few tolerances whose error over ``ACC_ORBITS`` orbits is no larger
  than the 3D kernel's (errors against heyoka at tol 1e-16).

Usage: ``python benchmarks/bench_euler3d.py [n_orbits]`` (default 10 timed orbits, best of
5 interleaved rounds).
"""
import math
import sys

import numpy as np

from hy51lib import HY51_3D, euler3d, planar
from hy51lib.run.timing import best_of_interleaved
from hy51lib.testing import peers

ANGLES0 = (-0.01, -0.01, math.pi)
OMEGA0 = (0.01, -0.005, 964.0)
ACC_ORBITS = 5
HEYOKA_TOLS = (1e-12, 1e-13, 1e-14, 1e-15)
ROUNDS = 5


def heyoka_integrator(body, tol):
    return peers.heyoka_euler3d(body, tol)


def heyoka_run(ta, n_orbits):
    R0 = euler3d.rotation_matrix(euler3d.angles_to_quaternion(ANGLES0))
    ta.time = -math.pi
    ta.state[:] = list(R0.ravel()) + list(OMEGA0)
    grid = -math.pi + 2 * math.pi * np.arange(n_orbits + 1)
    return ta.propagate_grid(grid, max_delta_t=0.5)[-1][:, 9:12]


def main(n_orbits=10):
    body = HY51_3D
    flat = body.replace(moments=None, sigma=body.sigma)
    # Warm up (numba loads from its disk cache, heyoka compiles).
    euler3d.aphelion_section_3d(ANGLES0, OMEGA0, 1, body)
    planar.aphelion_section(math.pi, 964.0, 1, flat)

    # Accuracy over ACC_ORBITS against heyoka at 1e-16.
    ref = heyoka_run(heyoka_integrator(body, 1e-16), ACC_ORBITS)
    err3d = np.max(np.abs(euler3d.aphelion_section_3d(ANGLES0, OMEGA0, ACC_ORBITS, body)[1] - ref))
    tas, errs = {}, {}
    for tol in HEYOKA_TOLS:
        tas[tol] = heyoka_integrator(body, tol)
        errs[tol] = float(np.max(np.abs(heyoka_run(tas[tol], ACC_ORBITS) - ref)))
    ok = [t for t in HEYOKA_TOLS if errs[t] <= err3d]
    tol_h = max(ok) if ok else min(HEYOKA_TOLS)

    # Interleaved rounds, best of each: robust to other load on a shared machine.
    runs = {"3d": lambda: euler3d.aphelion_section_3d(ANGLES0, OMEGA0, n_orbits, body),
            "planar": lambda: planar.aphelion_section(math.pi, 964.0, n_orbits, flat),
            "heyoka": lambda: heyoka_run(tas[tol_h], n_orbits)}
    t3, tp, th = best_of_interleaved(list(runs.values()), ROUNDS)
    steps = euler3d.quaternion_section(euler3d.angles_to_quaternion(ANGLES0), OMEGA0, n_orbits,
                                       body)[-1]
    ms3, msp, msh = (1e3 * t / n_orbits for t in (t3, tp, th))
    print(f"964 n, {n_orbits} orbits from the Fig. 8 start; error = max |Omega - heyoka(1e-16)| "
          f"over {ACC_ORBITS} orbits")
    print(f"  euler3d (DOP853, rtol=atol={euler3d.DEFAULT_RTOL:g}): {ms3:8.2f} ms/orbit  "
          f"error {err3d:.1e} n  ({steps / n_orbits:.0f} steps/orbit)")
    print(f"  planar  (DOP853, rtol=atol={planar.DEFAULT_RTOL:g}): {msp:8.2f} ms/orbit")
    print("  heyoka errors: " + ", ".join(f"tol {t:g}: {errs[t]:.1e} n" for t in HEYOKA_TOLS))
    print(f"  heyoka  (Taylor, tol={tol_h:g}, compact_mode=False): {msh:8.2f} ms/orbit  "
          f"error {errs[tol_h]:.1e} n")
    print(f"ratios: euler3d / planar = {ms3 / msp:.2f}, heyoka / euler3d = {msh / ms3:.2f}")
    return dict(ms_euler3d=ms3, ms_planar=msp, ms_heyoka=msh, heyoka_tol=tol_h,
                err_euler3d=float(err3d), err_heyoka=errs[tol_h])


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
