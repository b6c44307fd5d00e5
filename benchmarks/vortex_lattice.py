"""Speed (and, with --convergence, resolution) of the vortex-lattice air on the flapper.

Default: the nominal 10-beat flight (2 settling beats first) with --physics vortex-lattice and with
--physics paper, in one process after a warm-up flight (numba compiled), and where the time goes:
the aero kernel alone along the same motion, split into the per-step part (solve, loads, the forming
ring), found by flying the kernel with the wake clock stopped, and the rest: the wake steps (free-wake
convection, far-wake velocity) with the near rows. Prints, last lines:

    vortex-lattice flight wall: X s
    vortex-lattice/paper flight wall ratio: X

--convergence flies the nominal case (10 beats) at the defaults and with M doubled, N doubled and
the wake step halved, and prints the change of mean C_L, C_D and L/D (the aim: within 3 %).
--thorax times `simulate_thorax(physics="vortex-lattice")` to steady state.
--wake-age flies the nominal case (10 beats) at wake_chords = 24 (the default), 48 and 96 and prints mean
C_L, C_D, L/D and their change, with the CPU time of the kernel alone along the nominal motion of the
paper air's 10-beat flight (CPU time: less sensitive than wall time to other jobs on the machine).

Run: python benchmarks/vortex_lattice.py [--convergence] [--thorax] [--wake-age]
"""
import os
import sys
import time

import numpy as np

from mjflap import KinematicParams, RunConfig
from mjflap.aero import get_model
from mjflap.aero import uvlm_core as core
from mjflap.lab.runner import run_flapper


def _fly_kernel(m, tr, n=None):
    """Fly model ``m`` alone along the first ``n`` samples of the trace ``tr`` (all by default)."""
    n = tr.t.size if n is None else n
    m.wrench(tr.strips, 1.2, tr.theta[:n, 1], tr.dtheta[:n, 0], tr.dtheta[:n, 1], theta_f=tr.theta[:n, 0],
             t=tr.t[:n])


def _timed_kernel(m, tr):
    """s: the kernel along the whole trace."""
    t0 = time.perf_counter()
    _fly_kernel(m, tr)
    return time.perf_counter() - t0


def _wall_without_wake_steps(m, tr):
    """s: the kernel along the whole trace with the wake clock stopped: the per-step part alone (solve,
    loads, the forming ring, the skin friction)."""
    buf = m.kernel_data(tr.strips)
    ds = buf[core.I_DS]
    buf[core.I_DS] = 1e9
    try:
        return _timed_kernel(m, tr)
    finally:
        buf[core.I_DS] = ds


def _flight(physics, cycles=10):
    t0 = time.perf_counter()
    r = run_flapper(KinematicParams(), config=RunConfig(physics=physics, cycles=cycles))
    return time.perf_counter() - t0, r


def speed():
    _flight("vortex-lattice", cycles=1)          # compile (cached on disk afterwards)
    _flight("paper", cycles=1)
    wall_vl, r = _flight("vortex-lattice")
    wall_p, _ = _flight("paper")
    # the kernel alone along the recorded (true) motion of the whole flight; the flight's physics ran
    # 4 steps per sample, the kernel here runs once per sample
    tr = r.trace
    m = get_model("vortex-lattice")
    k_all = _timed_kernel(m, tr)
    sheds = m.wake()["sheds"]
    k_step = _wall_without_wake_steps(m, tr)
    n = tr.t.size
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"machine: {os.cpu_count()} cores, 1-minute load average {load:.2f} at the end (other jobs slow "
          f"every figure here)")
    print(f"nominal flight: 2 settling + 10 measured beats, {n * r.substeps * 12 // 10} physics steps "
          f"({r.sample_rate * r.substeps:.0f} Hz)")
    print(f"paper flight wall: {wall_p:.2f} s")
    print(f"kernel alone over the 10 measured beats at the DAQ rate ({n} samples): {k_all:.2f} s, "
          f"{sheds} wake steps")
    print(f"  per-step part without wake steps (solve, loads, the forming ring, the skin friction): {k_step:.2f} s")
    print(f"  wake steps and the near wake: {k_all - k_step:.2f} s "
          f"({1e3 * (k_all - k_step) / max(sheds, 1):.1f} ms per wake step, near wake included)")
    print("cost grows with (M N)^2 per step (solve, loads), with N per step and near row, and with "
          "(K N)^2 per wake step, K = wake_chords / wake_step rows")
    print(f"vortex-lattice flight wall: {wall_vl:.2f} s")
    print(f"vortex-lattice/paper flight wall ratio: {wall_vl / wall_p:.2f}")


def convergence():
    base = None
    for label, opts in (("defaults", ""), ("M x 2", ":M=8"), ("N x 2", ":N=16"), ("wake step / 2", ":wake_step=0.25")):
        t0 = time.perf_counter()
        r = run_flapper(KinematicParams(), config=RunConfig(physics="vortex-lattice" + opts, model="paper"))
        m = r.measured
        row = np.array([m.CL, m.CD, m.L_over_D])
        if base is None:
            base = row
        ch = 100 * (row / base - 1)
        print(f"{label:<14} CL {m.CL:.4f} ({ch[0]:+.2f} %)  CD {m.CD:.4f} ({ch[1]:+.2f} %)  "
              f"L/D {m.L_over_D:.4f} ({ch[2]:+.2f} %)  wall {time.perf_counter() - t0:.1f} s")


def wake_age():
    tr = run_flapper(KinematicParams(), config=RunConfig(physics="paper", cycles=10)).trace
    base = None
    for chords in (24, 48, 96):
        spec = f"vortex-lattice:wake_chords={chords}"
        m = run_flapper(KinematicParams(), config=RunConfig(physics=spec)).measured
        row = np.array([m.CL, m.CD, m.L_over_D])
        base = row if base is None else base
        ch = 100 * (row / base - 1)
        model = get_model(spec)
        _fly_kernel(model, tr, 50)                  # compile
        t0 = time.process_time()
        _fly_kernel(model, tr)
        cpu = time.process_time() - t0
        print(f"wake_chords {chords:<3} CL {m.CL:.4f} ({ch[0]:+.1f} %)  CD {m.CD:.4f} ({ch[1]:+.1f} %)  "
              f"L/D {m.L_over_D:.4f} ({ch[2]:+.1f} %)  kernel {cpu:.2f} s CPU, {model.wake()['sheds']} wake steps "
              f"over {tr.t.size} samples")


def thorax():
    from mjflap.thorax.steady_state import simulate_thorax
    t0 = time.perf_counter()
    th = simulate_thorax(physics="vortex-lattice")
    print(f"thorax to steady state with vortex-lattice: {th.cycles} beats, Theta_f {th.theta_f_deg:.2f} deg, "
          f"wall {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    if "--convergence" in sys.argv:
        convergence()
    elif "--thorax" in sys.argv:
        thorax()
    elif "--wake-age" in sys.argv:
        wake_age()
    else:
        speed()
