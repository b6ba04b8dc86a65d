"""Is the compiled core exact on this machine? The checks, made once per process at first use.

highway-env computes with NumPy; the kernels compute with libm (through Numba). Where the two
agree bit for bit on a few thousand values the kernels use libm, where they do not:

- ``sin``, ``cos``, ``sqrt`` (every kernel) and ``np.dot`` of 2-vectors (``"fma"`` or ``"plain"``,
  whichever NumPy does) must agree, or the compiled core is unavailable (:func:`compiled_available`)
  and the env runs highway-env's own code (``simulation="reference"``) with a warning;
- ``tan``, ``arctan``, ``arcsin``, ``power`` decide the road's path (:func:`libm_exact`): all four
  equal (the AVX2 CPUs measured) runs a policy step in one compiled call, any differing (NumPy's
  AVX-512 loops) runs the staged substep with NumPy on the arrays
  (:func:`sb3_mqlc.envs.compiled.road.substep_staged`);
- the compiled polygon test is compared with highway-env's ``handle_collisions`` on 200 close
  pairs; where it differs the candidate pairs go through highway-env's own code on the objects.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.behavior import IDMVehicle

from sb3_mqlc.envs.compiled.kinematics import handle_collisions
from sb3_mqlc.envs.compiled.layout import scene
from sb3_mqlc.envs.compiled.objects import lane_table, pack_vehicles
from sb3_mqlc.envs.compiled.utils import dot_fma, dot_plain, jit

_CHECKED: dict[str, str] = {}


def _samples() -> np.ndarray:
    rng = np.random.default_rng(12345)
    return np.concatenate(
        [rng.normal(0.0, 1e-3, 500), rng.normal(0.0, 0.05, 1000), rng.uniform(-4.0, 4.0, 1500), [0.0, -0.0, 1.0, 0.5]]
    )


@jit
def _libm(x: np.ndarray) -> np.ndarray:
    out = np.empty((7, x.shape[0]))
    for i in range(x.shape[0]):
        out[0, i] = math.sin(x[i])
        out[1, i] = math.cos(x[i])
        out[2, i] = math.sqrt(abs(x[i]))
        out[3, i] = math.tan(x[i])
        out[4, i] = math.atan(x[i] * 20)
        out[5, i] = math.asin(max(min(x[i], 1.0), -1.0))
        out[6, i] = abs(x[i]) * abs(x[i])
    return out


@jit
def _libm_pow(bases: np.ndarray, exponents: np.ndarray) -> np.ndarray:
    out = np.empty((exponents.shape[0], bases.shape[0]))
    for e in range(exponents.shape[0]):
        for b in range(bases.shape[0]):
            out[e, b] = math.pow(bases[b], exponents[e])
    return out


def compiled_primitives() -> dict[str, str]:
    """How the compiled core reproduces each NumPy primitive on this machine (checked once, on first use).

    ``sin``, ``cos``, ``sqrt``, ``tan``, ``arctan``, ``arcsin``, ``power``: ``"libm"`` where Numba's
    results equal NumPy's, else ``"differs"``; ``square``: ``"libm"`` where ``x * x`` equals
    ``np.power(x, 2)``; ``dot`` (2-vectors): ``"fma"`` or ``"plain"``, whichever equals ``np.dot``,
    else ``"differs"``; ``collision``: ``"compiled"`` or ``"highway-env"`` (see the module).
    """
    if _CHECKED:
        return dict(_CHECKED)
    x = _samples()
    libm = _libm(x)
    numpy = (
        np.sin(x),
        np.cos(x),
        np.sqrt(np.abs(x)),
        np.tan(x),
        np.arctan(x * 20),
        np.arcsin(np.clip(x, -1.0, 1.0)),
        np.power(np.abs(x), 2),
    )
    names = ("sin", "cos", "sqrt", "tan", "arctan", "arcsin", "square")
    for row, (name, reference) in enumerate(zip(names, numpy)):
        _CHECKED[name] = "libm" if np.array_equal(libm[row], reference) else "differs"
    bases = np.abs(x[::3])
    exponents = np.array([3.5, 4.0, 4.5, 5.0, 3.7320508075688772, 4.1])
    same_power = np.array_equal(_libm_pow(bases, exponents), np.power(bases[None, :], exponents[:, None]))
    _CHECKED["power"] = "libm" if same_power else "differs"
    rng = np.random.default_rng(7)
    rows = rng.normal(0.0, 10.0, (1500, 4)) * [1, 1, 1, 0.05]
    expected = [float(np.dot(r[:2], r[2:])) for r in rows]
    _CHECKED["dot"] = "differs"
    for name, fn in (("fma", dot_fma), ("plain", dot_plain)):
        if all(fn(*r) == e for r, e in zip(rows.tolist(), expected)):
            _CHECKED["dot"] = name
            break
    _CHECKED["collision"] = "compiled" if _collisions_agree(_CHECKED["dot"] == "fma") else "highway-env"
    return dict(_CHECKED)


REQUIRED = ("sin", "cos", "sqrt", "square", "dot")
"""The primitives that must agree for the compiled core to run at all."""
LIBM_PATH = ("tan", "arctan", "arcsin", "power")
"""The primitives that must agree for a policy step in one compiled call."""


def compiled_available() -> tuple[bool, str]:
    """``(True, "")`` where the compiled core is exact on this machine, else ``(False, reason)``."""
    how = compiled_primitives()
    bad = [name for name in REQUIRED if how[name] == "differs"]
    if bad:
        return False, f"compiled primitives differ from NumPy here: {bad}"
    return True, ""


def libm_exact() -> bool:
    """Whether NumPy's ``tan``, ``arctan``, ``arcsin`` and ``power`` equal libm's here (one compiled call per step)."""
    how = compiled_primitives()
    return all(how[name] == "libm" for name in LIBM_PATH)


def collision_scenes(count: int, seed: int) -> list[tuple[Any, Any]]:
    """Pairs of highway-env vehicles close enough for the polygon test (touching, overlapping or near)."""
    rng = np.random.default_rng(seed)
    road = Road(RoadNetwork.straight_road_network(6, length=500.0))
    scenes = []
    for _ in range(count):
        a = IDMVehicle(road, [100.0 + rng.uniform(-1, 1), 4.0 + rng.uniform(-1, 1)], float(rng.normal(0, 0.2)),
                       float(rng.uniform(0, 40)))  # fmt: skip
        offset = rng.uniform([-8, -4], [8, 4])
        b = IDMVehicle(road, a.position + offset, float(rng.normal(0, 0.2)), float(rng.uniform(0, 40)))
        scenes.append((a, b))
    return scenes


@jit
def _collide_two(vehicles: np.ndarray, lanes: np.ndarray, dt: float, fma_dot: bool) -> None:
    handle_collisions(scene(vehicles, lanes, np.array([0, 2], dtype=np.int64), fma_dot), 0, 1, dt)


def compiled_collision_matches(a: Any, b: Any, dt: float, fma_dot: bool) -> bool:
    """Whether the compiled ``handle_collisions`` gives exactly what ``a.handle_collisions(b, dt)`` gives."""
    records = pack_vehicles([a, b])
    records["cos"], records["sin"] = np.cos(records["heading"]), np.sin(records["heading"])
    _collide_two(records, lane_table(a.road)[1], dt, fma_dot)
    a.handle_collisions(b, dt)
    for r, v in zip(records, (a, b)):
        impact = None if not r["has_impact"] else [float(r["impact_x"]), float(r["impact_y"])]
        stock = None if v.impact is None else v.impact.tolist()
        if impact != stock or bool(r["crashed"]) != v.crashed:
            return False
    return True


def _collisions_agree(fma_dot: bool) -> bool:
    return all(compiled_collision_matches(a, b, 1 / 15, fma_dot) for a, b in collision_scenes(200, 2024))
