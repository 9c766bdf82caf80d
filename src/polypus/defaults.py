"""One registry of polypus's defaults and unit factors.

Every default that more than one module uses lives here, so that a command,
a study and the documentation cannot disagree. Values are plain constants:
a caller that wants another value passes it, nothing here is mutated.

Units: SI inside (m, kg, s, N, rad); millimetres, degrees and kilopascals
only at the edges (files, options), converted with the factors below.
"""

from __future__ import annotations

import numpy as np

#: Metres per millimetre.
MM = 1e-3
#: Pascals per kilopascal.
KPA = 1e3

#: Gravity in the world frame [m/s^2]: world -y is down (the paper's Eq. 6, 8).
GRAVITY_WORLD_M_S2 = np.array([0.0, -9.81, 0.0])
GRAVITY_WORLD_M_S2.setflags(write=False)

#: Gauge vacuum at which the built-in catalogue's capacities are rated [kPa].
DEFAULT_VACUUM_KPA = -70.0
#: Default safety factor on the peak MVF (vendor practice: >= 1.5 for smooth dense parts,
#: 2 or more for porous, oily or swivelled ones).
DEFAULT_SAFETY_FACTOR = 2.0
#: Standard atmosphere [kPa]: a gauge vacuum cannot go below -ATMOSPHERE_KPA.
ATMOSPHERE_KPA = 101.325

#: Solver used when none is named: "auto" is the compiled batched solver where it
#: imports, else Clarabel (see :func:`polypus.mvf.registry.resolve_solver`).
DEFAULT_SOLVER = "auto"
#: Steps from which a job whose solver is "auto" compiles the fast solver's kernels when
#: they are not compiled on this machine yet (:func:`polypus.mvf.registry.solver_for_job`);
#: smaller jobs take Clarabel. Set when compiling the trajectory kernels cost about 28 s and
#: Clarabel about 180 us a step along a trajectory (the paper scenarios: 4.5 s for 24,762
#: steps): 28 s / 180 us = 155,000 steps. The kernels have grown since: the compile now
#: takes 58-80 s (`python benchmarks/bench_solver.py`, "cold start"; 63 s in a quiet hour,
#: with Clarabel at 140 us a 6-cup and 294 us a 12-cup step), so one job breaks even at
#: 200,000-450,000 steps. The threshold stays below that: the compile is paid once per
#: machine (numba's cache), and every later job on the machine gets the fast solver.
AUTO_COMPILE_MIN_STEPS = 150_000

#: Contact model of the sizing commands (size, fastest, robust, worst-case) where neither the
#: scenario nor --contact names one: the one that is not below the simulated onset (README, "Contact models").
SIZING_CONTACT_MODEL = "stable"

#: Relative tolerance (of max(1 N, MVF)) under which a cup is said to be at zero
#: normal force or at its friction limit.
BINDING_RTOL = 1e-5

#: Relative tolerance (of the peak MVF) within which two steps' MVFs count as the same peak: the
#: reported peak time is the first such step's, so a curve with two equal peaks (a symmetric grasp)
#: or a flat top (a hold) reports the same time whichever solver's last digits made one a hair higher.
#: Above what separates two equal peaks in a solver's answer (1e-10 relative in the fast solver's on
#: the symmetric prism locations; Clarabel stops at a 1e-8 gap), and small enough that a smooth peak
#: rarely moves: 14 of the 1,000 `box-mu-T` peak times are one 1 ms step earlier than np.argmax's
#: (1e-6 would move 132).
PEAK_TIE_RTOL = 1e-7

#: Most time steps a trajectory may be sampled on (about 0.8 kB each in the solver):
#: beyond it a run is refused before any work, naming dt_s and the motion's length.
MAX_STEPS = 10_000_000

#: Ratio of the smallest to the largest singular value of the length-normalised
#: equilibrium matrix under which a grasp is reported as ill-conditioned (cups
#: nearly on one line: the MVF is then very sensitive to their placement).
ILL_CONDITIONED_RATIO = 1e-3

#: Steps per chunk when a long solve reports its progress.
PROGRESS_CHUNK_STEPS = 20_000

#: Grid points along the moving parts of a path in ``polypus retime`` (TOPP-RA's discretisation).
RETIME_GRID_POINTS = 500

#: Most threads ``polypus reproduce`` solves its scenarios on (no more than the machine's cores).
REPRODUCE_THREADS = 4
