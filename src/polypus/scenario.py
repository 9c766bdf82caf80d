"""Scenario files: a typed, validated description of one manipulation.

A scenario is a TOML file with the tables ``[gripper]``, ``[body]``,
``[grasp]`` and ``[motion]`` plus ``mu`` and ``dt_s`` at the top level (see
the README for every field). Lengths are in millimetres and angles in degrees
in the file, with the unit in the key; they are converted to SI when the
scenario is assembled (:mod:`polypus.pipeline`). Unknown or misspelled keys
are errors, and every error names the field and the allowed range.

The paper's cases ship as built-in scenarios in ``polypus/scenarios``.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

Vector3 = tuple[float, float, float]
PositiveFloat = Annotated[float, Field(gt=0)]


class ScenarioError(ValueError):
    """Bad input: an unreadable file, an unknown scenario, a value out of range."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class GripperSpec(_Strict):
    fingers: int = Field(2, ge=1, le=4, description="fingers, one per palm edge")
    phalanxes: int = Field(3, ge=1, le=12, description="phalanxes (and cups) per finger")
    phalanx_length_mm: PositiveFloat = 85.0
    phalanx_height_mm: PositiveFloat = 45.0
    phalanx_width_mm: PositiveFloat = 40.0
    palm_side_mm: PositiveFloat = 100.0


class BoxSpec(_Strict):
    type: Literal["box"]
    size_mm: tuple[PositiveFloat, PositiveFloat, PositiveFloat]
    mass_kg: PositiveFloat


class TrapezoidSpec(_Strict):
    type: Literal["trapezoid"]
    top_mm: PositiveFloat
    bottom_mm: PositiveFloat
    height_mm: PositiveFloat
    thickness_mm: PositiveFloat
    mass_kg: PositiveFloat


class SphereSpec(_Strict):
    type: Literal["sphere"]
    radius_mm: PositiveFloat
    mass_kg: PositiveFloat


class PrismSpec(_Strict):
    type: Literal["prism"]
    vertices_mm: list[tuple[float, float]] = Field(min_length=3)
    thickness_mm: PositiveFloat
    mass_kg: PositiveFloat


class MeshSpec(_Strict):
    """A triangle mesh (STL, OBJ, PLY): a built-in mesh name or a file relative to the scenario."""

    type: Literal["mesh"]
    file: str = Field(min_length=1, description="built-in mesh name (see polypus.meshes) or mesh file")
    mass_kg: PositiveFloat | None = None
    density_kg_m3: PositiveFloat | None = None
    mesh_unit_mm: PositiveFloat = Field(1000.0, description="length of one mesh unit [mm]: 1 for a mesh in mm, 1000 in m")

    @model_validator(mode="after")
    def _mass_or_density(self) -> "MeshSpec":
        if (self.mass_kg is None) == (self.density_kg_m3 is None):
            raise ValueError("give exactly one of mass_kg and density_kg_m3")
        return self


BodySpec = Annotated[Union[BoxSpec, TrapezoidSpec, SphereSpec, PrismSpec, MeshSpec],
                     Field(discriminator="type")]


class GraspSpec(_Strict):
    point_mm: Vector3 = Field(description="palm centre's foot on the surface, object frame")
    finger_axis: Vector3 = (1.0, 0.0, 0.0)
    standoff_mm: PositiveFloat | None = Field(None, description="palm to surface; default: phalanx height")
    cup_stroke_mm: PositiveFloat = 10.0
    max_tilt_deg: float = Field(20.0, gt=0, le=90)
    max_hinge_deg: float = Field(90.0, gt=0, le=180)


class RotationSpec(_Strict):
    type: Literal["rotation"]
    axis: Vector3 = (0.0, 0.0, 1.0)
    pivot_mm: Vector3
    theta_start_deg: float = 0.0
    theta_end_deg: float
    duration_s: PositiveFloat
    t1_fraction: float = Field(1.0 / 3.0, gt=0, lt=1)
    t2_fraction: float = Field(2.0 / 3.0, gt=0, lt=1)
    hold_before_s: float = Field(0.0, ge=0)
    hold_after_s: float = Field(0.0, ge=0)

    @model_validator(mode="after")
    def _switching_order(self) -> "RotationSpec":
        if self.t2_fraction < self.t1_fraction:
            raise ValueError("t2_fraction must be >= t1_fraction")
        if all(a == 0 for a in self.axis):
            raise ValueError("axis must not be the zero vector")
        return self

    @property
    def total_s(self) -> float:
        return self.hold_before_s + self.duration_s + self.hold_after_s


class _SegmentLaw(_Strict):
    law: Literal["piecewise-constant", "quintic"] = "piecewise-constant"
    t1_fraction: float = Field(1.0 / 3.0, gt=0, lt=1)
    t2_fraction: float = Field(2.0 / 3.0, gt=0, lt=1)
    blend_s: float = Field(0.0, description="start this long before the previous segment ends [s]; "
                                            "0 = rest to rest (range checked by the path)")

    @model_validator(mode="after")
    def _switching_order(self):
        if self.t2_fraction < self.t1_fraction:
            raise ValueError("t2_fraction must be >= t1_fraction")
        return self


class TranslationSegmentSpec(_SegmentLaw):
    type: Literal["translation"]
    name: str = ""
    vector_mm: Vector3 = Field(description="displacement of the object, world frame")
    duration_s: PositiveFloat


class RotationSegmentSpec(_SegmentLaw):
    type: Literal["rotation"]
    name: str = ""
    axis: Vector3 = Field(description="rotation axis, world frame (right-hand rule)")
    point_mm: Vector3 = Field(description="a point of the axis, world frame")
    angle_deg: float
    duration_s: PositiveFloat

    @model_validator(mode="after")
    def _nonzero_axis(self) -> "RotationSegmentSpec":
        if all(a == 0 for a in self.axis):
            raise ValueError("axis must not be the zero vector")
        return self


class HoldSegmentSpec(_Strict):
    type: Literal["hold"]
    name: str = ""
    duration_s: PositiveFloat


SegmentSpec = Annotated[Union[TranslationSegmentSpec, RotationSegmentSpec, HoldSegmentSpec],
                        Field(discriminator="type")]


def _check_blends(segments: list) -> None:
    """Raise a ValidationError at ``segments.k.blend_s`` for a blend out of its range.

    A blend needs a moving previous segment and is at most the shorter of the
    two durations [s] (see :class:`polypus.paths.Path`).
    """
    from pydantic_core import InitErrorDetails, PydanticCustomError

    for k, s in enumerate(segments):
        blend = getattr(s, "blend_s", 0.0)
        previous = segments[k - 1] if k > 0 else None
        if blend == 0:
            continue
        if previous is None or previous.type == "hold":
            where = "the first segment" if previous is None else "a segment after a hold"
            msg = f"must be 0 for {where} (nothing moving to blend with)"
        else:
            limit = min(s.duration_s, previous.duration_s)
            if 0 <= blend <= limit:
                continue
            msg = (f"must be in [0, {limit:g}] s (at most this segment's and the previous segment's "
                   f"duration)")
        error = PydanticCustomError("blend_range", msg)
        raise ValidationError.from_exception_data(
            "PathSpec", [InitErrorDetails(type=error, loc=("segments", k, "blend_s"), input=blend)])


def _segments_total_s(segments: list) -> float:
    """End of the last segment [s], blends accounted (as :attr:`polypus.paths.Path.total_s`)."""
    t = 0.0
    for s in segments:
        t = (t - getattr(s, "blend_s", 0.0)) + s.duration_s
    return t


class PathFile(_Strict):
    """A named path file (``polypus/scenarios/paths/*.toml``)."""

    name: str = ""
    description: str = ""
    segments: list[SegmentSpec] = Field(min_length=1)

    @model_validator(mode="after")
    def _blends(self) -> "PathFile":
        _check_blends(self.segments)
        return self


class PathSpec(_Strict):
    """A chain of segments (see :mod:`polypus.paths`): inline, or from a named path file.

    ``source`` is a built-in path name (``polypus/scenarios/paths``) or a path
    TOML file relative to the scenario; its segments are read in at validation.
    The world frame is the object frame at the start; gravity is world -y.
    """

    type: Literal["path"]
    source: str | None = None
    segments: list[SegmentSpec] = Field(default_factory=list)

    @model_validator(mode="before")
    @classmethod
    def _read_source(cls, data):
        if isinstance(data, dict) and data.get("source") and "segments" not in data:
            from .paths import read_path_toml

            raw, label = read_path_toml(str(data["source"]))
            try:
                path_file = PathFile.model_validate(raw)
            except ValidationError as exc:
                raise ValueError(_format_validation_error(label, exc)) from None
            data = {**data, "segments": [s.model_dump() for s in path_file.segments]}
        return data

    @model_validator(mode="after")
    def _has_segments(self) -> "PathSpec":
        if not self.segments:
            raise ValueError("a path needs segments: give [[motion.segments]] or source = a path name")
        _check_blends(self.segments)
        return self

    @property
    def total_s(self) -> float:
        """End of the last segment [s] (a blended segment starts before the previous one ends)."""
        return _segments_total_s(self.segments)


class TrajectoryCSVSpec(_Strict):
    """A sampled pose (CSV: t_s, x_m, y_m, z_m, qw, qx, qy, qz), file relative to the scenario."""

    type: Literal["trajectory"]
    file: str = Field(min_length=1)

    @model_validator(mode="after")
    def _readable(self) -> "TrajectoryCSVSpec":
        from .paths import read_trajectory_csv

        read_trajectory_csv(self.file)
        return self

    @property
    def total_s(self) -> float:
        from .paths import read_trajectory_csv

        t = read_trajectory_csv(self.file)[0]
        return float(t[-1] - t[0])


MotionSpec = Annotated[Union[RotationSpec, PathSpec, TrajectoryCSVSpec], Field(discriminator="type")]


class PaperValue(_Strict):
    quantity: Literal["peak_mvf_N", "peak_theta_deg", "peak_time_s", "final_mvf_N"]
    value: float
    note: str = ""


class Scenario(_Strict):
    name: str
    description: str = ""
    figure: str = ""
    mu: PositiveFloat = Field(description="Coulomb friction coefficient at the cups")
    dt_s: PositiveFloat = Field(description="time step")
    gripper: GripperSpec = GripperSpec()
    body: BodySpec
    grasp: GraspSpec
    motion: MotionSpec
    paper: list[PaperValue] = []

    @model_validator(mode="after")
    def _dt_within_motion(self) -> "Scenario":
        if self.dt_s > self.motion.total_s:
            raise ValueError(
                f"dt_s must be <= the motion's total time ({self.motion.total_s:g} s), got {self.dt_s:g}"
            )
        return self


def _format_validation_error(source: str, exc: ValidationError) -> str:
    err = exc.errors()[0]
    tags = {"box", "trapezoid", "sphere", "prism", "rotation", "function-after",
            "mesh", "path", "trajectory", "translation", "hold"}
    loc = ".".join(str(p) for p in err["loc"] if str(p) not in tags and not str(p).startswith("function"))
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = "unknown key (misspelled?)"
    elif err["type"] == "missing":
        msg = "missing required field"
    elif "input" in err and not isinstance(err["input"], dict):
        msg += f" (got {err['input']!r})"
    more = f" (and {len(exc.errors()) - 1} more)" if len(exc.errors()) > 1 else ""
    return f"{source}: {loc or 'scenario'}: {msg}{more}"


def parse_scenario(data: dict, source: str = "scenario") -> Scenario:
    """Validate a scenario given as a dictionary (e.g. parsed TOML)."""
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_format_validation_error(source, exc)) from None


def builtin_names() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    folder = resources.files("polypus") / "scenarios"
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))


def read_scenario_toml(name_or_path: str | Path) -> tuple[dict, str]:
    """Raw TOML data of a built-in scenario name or a file path, and its source label.

    For a file, the mesh, path and trajectory files it names are made relative to its folder.
    """
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ScenarioError(f"{path}: no such scenario file")
        text, source, folder = _read_text(path), str(path), path.parent
    else:
        name = str(name_or_path)
        if name not in builtin_names():
            raise ScenarioError(
                f"unknown scenario {name!r}: not a file and not a built-in "
                f"(see `polypus scenarios`)"
            )
        text = (resources.files("polypus") / "scenarios" / f"{name}.toml").read_text(encoding="utf-8")
        source, folder = name, None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    # Files a scenario names are relative to it, for every reader (solve, sweeps, worst case).
    return (data if folder is None else _resolve_files(data, folder)), source


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read: {exc}") from None


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a built-in scenario (by name) or a TOML file (by path)."""
    data, source = read_scenario_toml(name_or_path)
    return parse_scenario(data, source)


def _resolve_files(data: dict, folder: Path) -> dict:
    """Read the files a scenario names (mesh, path source, trajectory) relative to its folder.

    A name that is not a file there is left as it is: a built-in mesh or path
    name, or a path relative to the working directory.
    """
    def resolve(section: str, key: str) -> None:
        table = data.get(section)
        if isinstance(table, dict) and isinstance(table.get(key), str):
            candidate = folder / table[key]
            if not Path(table[key]).is_absolute() and candidate.is_file():
                data[section] = {**table, key: str(candidate)}

    data = dict(data)
    resolve("body", "file")
    resolve("motion", "source")
    resolve("motion", "file")
    return data
