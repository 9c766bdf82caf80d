"""What the cases of a sweep share: bodies, grasps, and the motions' kinematics and wrenches.

Most sweeps vary the friction, the mass or the timing of one scenario, so
most cases repeat work of another: the closure of the fingers depends on the
gripper, the body's shape and the grasp settings only; the sampled motion on
the motion and the time step only; the required wrench on those and the
body's mass properties. :class:`CaseCache` builds each once and hands the
same objects (so the same numbers) to every case that needs them.

Bodies and grasps live as long as one batch of cases (a body may be read
from a mesh file). The kinematics and wrenches of self-contained motions
(the paper's rotation, fully given by the scenario) live in the worker
process, the latest :data:`CACHED_STEPS` samples of them: the cases of one
batch usually differ in the motion (a product sweep varies its last input
fastest), and the batches on one worker repeat them.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from pydantic import BaseModel

from ..pipeline import Prepared, prepare
from ..scenario.build import build_body, build_grasp, build_gripper

#: Most samples (steps) of kinematics and wrenches a worker keeps (about 240 bytes each).
CACHED_STEPS = 250_000


def _key(*parts) -> str:
    return json.dumps([p.model_dump(mode="json") if isinstance(p, BaseModel) else p for p in parts],
                      sort_keys=True)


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


#: The worker process's motions (see the module docstring).
MOTIONS = _Motions()


class CaseCache:
    """Bodies and grasps already built in a batch; kinematics and wrenches already sampled by the worker."""

    def __init__(self, motions: _Motions | None = None) -> None:
        self._bodies: dict[str, Any] = {}
        self._grasps: dict[str, tuple] = {}
        self._motions = MOTIONS if motions is None else motions

    def prepare(self, scenario) -> Prepared:
        """:func:`polypus.pipeline.prepare` with the body, the grasp and the motion reused where they are the same."""
        body_key = _key(scenario.body)
        if body_key not in self._bodies:
            body = build_body(scenario)
            self._bodies[body_key] = (body, body.mass_kg, np.asarray(body.inertia_G).tobytes())
        body, mass_kg, inertia = self._bodies[body_key]
        shape = scenario.body.model_dump(mode="json", exclude={"mass_kg", "density_kg_m3"})
        grasp_key = _key(scenario.gripper, shape, scenario.grasp)
        if grasp_key not in self._grasps:
            gripper = build_gripper(scenario)
            self._grasps[grasp_key] = (gripper, build_grasp(scenario, gripper, body))
        gripper, grasp = self._grasps[grasp_key]
        motion_key = None
        if scenario.motion.type == "rotation":  # self-contained: no file that could change
            motion_key = (_key(scenario.motion), float(scenario.dt_s), mass_kg, inertia)
            hit = self._motions.get(motion_key)
            if hit is not None:
                return Prepared(scenario, gripper, body, grasp, *hit)
        prepared = prepare(scenario, gripper=gripper, body=body, grasp=grasp)
        if motion_key is not None:
            self._motions.put(motion_key, prepared.kinematics, prepared.wrench)
        return prepared
