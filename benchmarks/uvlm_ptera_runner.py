"""PteraSoftware's side of benchmarks/uvlm_crosscheck.py: flies one flat plate in PteraSoftware's
free-wake unsteady ring-vortex lattice and writes its time history as JSON.

Runs in PteraSoftware's own environment (benchmarks/.venv-ptera, never a dependency of mjflap):

    benchmarks/.venv-ptera/bin/python benchmarks/uvlm_ptera_runner.py CASE.json OUT.json

CASE.json (written by uvlm_crosscheck.py): the plate (root and tip chord c_root, c_tip m, span R m,
straight leading edge along +y), the panels (M chordwise, N spanwise, spacing "uniform" or
"cosine"), the motion (sweep about the geometry x axis, amplitude sweep_deg, then pitch about the
swept span axis, amplitude pitch_deg and phase pitch_phase_deg, both sine spacing with period T s;
pitch_axis_chords: the rotation point, chords behind the leading edge), the time steps (dt s,
steps), a fixed pitch pitch0_deg (optional, about the leading edge), a plunge plunge_m (optional, m
along geometry z, sine spacing with period T), the freestream (v_inf m/s along
geometry +x), the air (rho kg/m^3, nu m^2/s) and prescribed (False: the free wake). Optional, a
diagnostic of this benchmark only: wake_core_chords, a fixed core radius of every wake vortex in mean
chords (PteraSoftware's own is 0.03 mean chords at release, growing with age by Lamb-Oseen diffusion and
Squire's eddy viscosity; with this key the release radius is replaced and the age set to 0, so the core
stays fixed, as mjflap's Scully core does). It wraps the solver's ``_collapse_geometry``, which sets both
per step; the bound vortices keep PteraSoftware's 0.03 mean chords.

OUT.json: t (s), the whole wing's force in geometry axes F_G (steps, 3) N (zero before the first
results step), the tip trailing-edge corner in geometry axes (steps, 3) m (to check the pose), the
freestream vInf_G (3,) m/s and the wall time (s).
"""
import json
import logging
import sys
import time

import numpy as np
import pterasoftware as ps


def build_problem(case):
    airfoil = ps.geometry.airfoil.Airfoil(name="naca0012")      # only its (flat) camber line is meshed
    root = ps.geometry.wing_cross_section.WingCrossSection(
        airfoil=airfoil, num_spanwise_panels=int(case["N"]), chord=float(case["c_root"]),
        spanwise_spacing=case["spacing"])
    tip = ps.geometry.wing_cross_section.WingCrossSection(
        airfoil=airfoil, num_spanwise_panels=None, chord=float(case["c_tip"]),
        Lp_Wcsp_Lpp=(0.0, float(case["R"]), 0.0))
    wing = ps.geometry.wing.Wing(wing_cross_sections=[root, tip], name="plate", symmetric=False,
                                 angles_Gs_to_Wn_ixyz=(0.0, float(case.get("pitch0_deg", 0.0)), 0.0),
                                 num_chordwise_panels=int(case["M"]), chordwise_spacing=case["spacing"])
    airplane = ps.geometry.airplane.Airplane(wings=[wing], name="plate")
    T = float(case["T"])
    amps = (float(case["sweep_deg"]), float(case["pitch_deg"]), 0.0)
    wm = ps.movements.wing_movement.WingMovement(
        base_wing=wing,
        wing_cross_section_movements=[ps.movements.wing_cross_section_movement.WingCrossSectionMovement(
            base_wing_cross_section=s) for s in (root, tip)],
        ampAngles_Gs_to_Wn_ixyz=amps,
        periodAngles_Gs_to_Wn_ixyz=tuple(T if a > 0 else 0.0 for a in amps),
        phaseAngles_Gs_to_Wn_ixyz=(0.0, float(case["pitch_phase_deg"]) if amps[1] > 0 else 0.0, 0.0),
        rotationPointOffset_Gs_Ler=(float(case["pitch_axis_chords"]) * float(case["c_root"]), 0.0, 0.0),
        **plunge(case))
    am = ps.movements.airplane_movement.AirplaneMovement(base_airplane=airplane, wing_movements=[wm])
    op = ps.operating_point.OperatingPoint(rho=float(case["rho"]), vCg__E=float(case["v_inf"]), alpha=0.0,
                                           nu=float(case["nu"]))
    opm = ps.movements.operating_point_movement.OperatingPointMovement(base_operating_point=op)
    movement = ps.movements.movement.Movement(airplane_movements=[am], operating_point_movement=opm,
                                              delta_time=float(case["dt"]), num_steps=int(case["steps"]))
    return ps.problems.UnsteadyProblem(movement=movement, only_final_results=False)


def plunge(case):
    """The WingMovement keywords of the optional plunge: the leading-edge root moves along the geometry z
    axis, plunge_m m sine spacing with period T (none without the key)."""
    h = float(case.get("plunge_m", 0.0))
    if h == 0.0:
        return {}
    return dict(ampLer_Gs_Cgs=(0.0, 0.0, h), periodLer_Gs_Cgs=(0.0, 0.0, float(case["T"])))


def fix_wake_core(core_chords):
    """Give every wake vortex a fixed core of ``core_chords`` mean chords (see the module docstring): after
    each ``_collapse_geometry`` the wake's release radii are replaced and its ages zeroed. Patches the
    solver class, in this process only (one case a process)."""
    cls = ps.unsteady_ring_vortex_lattice_method.UnsteadyRingVortexLatticeMethodSolver
    original = cls._collapse_geometry

    def collapse(self):
        original(self)
        self._currentStackWakeRc0s[:] = core_chords * float(self.current_airplanes[0].wings[0].standard_mean_chord)
        self._current_wake_vortex_ages[:] = 0.0

    cls._collapse_geometry = collapse


def main(case_path, out_path):
    with open(case_path) as fh:
        case = json.load(fh)
    logging.disable(logging.WARNING)
    problem = build_problem(case)
    if case.get("wake_core_chords") is not None:
        fix_wake_core(float(case["wake_core_chords"]))
    solver = ps.unsteady_ring_vortex_lattice_method.UnsteadyRingVortexLatticeMethodSolver(unsteady_problem=problem)
    t0 = time.perf_counter()
    solver.run(prescribed_wake=bool(case["prescribed"]), calculate_streamlines=False, show_progress=False)
    wall = time.perf_counter() - t0
    F, tip, vinf = [], [], None
    for k in range(solver.num_steps):
        sp = solver.steady_problems[k]
        wing = sp.airplanes[0].wings[0]
        panels = np.ravel(wing.panels)
        f = np.zeros(3)
        for p in panels:
            if p.forces_GP1 is not None:
                f += p.forces_GP1
        F.append(f.tolist())
        tip.append(np.asarray(wing.panels[-1, -1].Brpp_GP1_CgP1, float).tolist())
        vinf = np.asarray(sp.operating_point.vInf_GP1__E, float).tolist()
    out = {"t": (np.arange(solver.num_steps) * solver.delta_time).tolist(), "F_G": F, "tip_te_G": tip,
           "vInf_G": vinf, "first_results_step": int(solver.first_results_step), "wall_s": wall,
           "delta_time": float(solver.delta_time), "version": ps.__version__ if hasattr(ps, "__version__") else "?"}
    with open(out_path, "w") as fh:
        json.dump(out, fh)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
