"""What the cases of a sweep share: bodies, grasps, and the motions' kinematics and wrenches.

Most sweeps vary the friction, the mass or the timing of one scenario, so
most cases repeat work of another: the closure of the fingers depends on the
gripper, the body's shape and the grasp settings only; the sampled motion on
the motion and the time step only; the required wrench on those and the
body's mass properties. :class:`CaseCache` builds each once and hands the
same objects (so the same numbers) to every case that needs them.

Bodies and grasps read from a mesh file live as long as one batch of cases
(the file may change between two sweeps on one cluster); those of the
other bodies (fully given by the scenario, like the gripper and the grasp)
live in the worker process, the latest :data:`CACHED_GRASPS` of them. The
kinematics and wrenches of self-contained motions (the paper's rotation,
fully given by the scenario) live in the worker process too, the latest
:data:`CACHED_STEPS` samples of them: the cases of one batch usually differ
in the motion (a product sweep varies its last input fastest), and the
batches on one worker repeat them.

The keys are the validated models' JSON (pydantic's, in field order): equal
keys are equal inputs, so a hit hands a case the very objects it would build.
"""

from __future__ import annotations

import numpy as np

from ..mvf.recent import Recent
from ..pipeline import Prepared, prepare
from ..scenario.build import build_body, build_grasp, build_gripper

#: Most samples (steps) of kinematics and wrenches a worker keeps (about 240 bytes each).
CACHED_STEPS = 250_000
#: Most bodies, and most grasps, of self-contained bodies a worker keeps.
CACHED_GRASPS = 32
#: Most mesh bodies (and grasps of them) one batch keeps: more than a batch has cases.
BATCH_CASES_MAX = 100_000


class _Motions:
    """The latest sampled motions and their wrenches, by motion, time step and mass properties."""

    def __init__(self, max_steps: int = CACHED_STEPS) -> None:
        self.max_steps = max_steps
        self._entries: dict[tuple, tuple] = {}

    def get(self, key: tuple):
        return self._entries.get(key)

    def put(self, key: tuple, kinematics, wrench: np.ndarray) -> None:
        if len(wrench) > self.max_steps:
            return
        self._entries[key] = (kinematics, wrench)
        while sum(len(w) for _, w in self._entries.values()) > self.max_steps:
            del self._entries[next(iter(self._entries))]


#: The worker process's motions, bodies and grasps (see the module docstring).
MOTIONS = _Motions()
BODIES = Recent(CACHED_GRASPS)
GRASPS = Recent(CACHED_GRASPS)


class CaseCache:
    """Bodies and grasps already built in a batch or by the worker; kinematics and wrenches already sampled."""

    def __init__(self, motions: _Motions | None = None) -> None:
        self._bodies = Recent(BATCH_CASES_MAX)  # the batch's mesh bodies and their grasps
        self._grasps = Recent(BATCH_CASES_MAX)
        self._motions = MOTIONS if motions is None else motions

    def prepare(self, scenario) -> Prepared:
        """:func:`polypus.pipeline.prepare` with the body, the grasp and the motion reused where they are the same."""
        kept = scenario.body.type != "mesh"  # self-contained: kept by the worker
        bodies, grasps = (BODIES, GRASPS) if kept else (self._bodies, self._grasps)
        body_key = scenario.body.model_dump_json()
        hit = bodies.get(body_key)
        if hit is None:
            body = build_body(scenario)
            hit = (body, body.mass_kg, np.asarray(body.inertia_G).tobytes())
            bodies.put(body_key, hit)
        body, mass_kg, inertia = hit
        shape = scenario.body.model_dump_json(exclude={"mass_kg", "density_kg_m3"})
        grasp_key = (scenario.gripper.model_dump_json(), shape, scenario.grasp.model_dump_json())
        built = grasps.get(grasp_key)
        if built is None:
            gripper = build_gripper(scenario)
            built = (gripper, build_grasp(scenario, gripper, body))
            grasps.put(grasp_key, built)
        gripper, grasp = built
        motion_key = None
        if scenario.motion.type == "rotation":  # self-contained: no file that could change
            motion_key = (scenario.motion.model_dump_json(), float(scenario.dt_s), mass_kg, inertia)
            cached = self._motions.get(motion_key)
            if cached is not None:
                return Prepared(scenario, gripper, body, grasp, *cached)
        prepared = prepare(scenario, gripper=gripper, body=body, grasp=grasp)
        if motion_key is not None:
            self._motions.put(motion_key, prepared.kinematics, prepared.wrench)
        return prepared
