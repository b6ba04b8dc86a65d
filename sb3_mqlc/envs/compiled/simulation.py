"""The compiled core behind highway-env's API: :class:`Simulation` (the arrays of a batch of roads and
the calls that step them) and :class:`CompiledRoad` (a highway-env ``Road`` simulated by one).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from highway_env.road.road import Road

from sb3_mqlc.envs.compiled import road as kernels
from sb3_mqlc.envs.compiled.checks import compiled_available, compiled_primitives, libm_exact
from sb3_mqlc.envs.compiled.controller import FASTER, IDLE, LANE_LEFT, LANE_RIGHT, SLOWER
from sb3_mqlc.envs.compiled.layout import KIND_MDP
from sb3_mqlc.envs.compiled.objects import (
    collide_objects,
    fast_lane_lookups,
    lane_table,
    pack_vehicles,
    refresh_arrays,
    sync_vehicles,
)

META_ACTION_CODES = {"LANE_LEFT": LANE_LEFT, "IDLE": IDLE, "LANE_RIGHT": LANE_RIGHT, "FASTER": FASTER, "SLOWER": SLOWER}


def action_codes(actions: dict[int, str]) -> np.ndarray:
    """``DiscreteMetaAction.actions`` (index -> name) as a table of meta-action codes (-1: no action)."""
    table = np.full(max(actions) + 1, -1, dtype=np.int64)
    for index, name in actions.items():
        table[index] = META_ACTION_CODES[name]
    return table


class Simulation:
    """The state of K roads in one set of arrays, and the compiled calls that step them.

    :param vehicles: the vehicle records of all roads (``layout.VEHICLE_DTYPE``)
    :param lanes: the lane records (the same for every road)
    :param starts: the first vehicle of each road, then the vehicle count
    :param objects: the highway-env objects of the records (for the collision test where the compiled
        one differs from highway-env's here)
    """

    def __init__(
        self,
        vehicles: np.ndarray,
        lanes: np.ndarray,
        starts: np.ndarray,
        objects: list[Any],
    ) -> None:
        ok, reason = compiled_available()
        if not ok:
            raise RuntimeError(f"the compiled simulation is unavailable: {reason}")
        self.vehicles, self.lanes, self.starts, self.objects = vehicles, lanes, starts, objects
        vehicles["env"] = np.repeat(np.arange(len(starts) - 1), np.diff(starts))
        how = compiled_primitives()
        self.fma_dot = how["dot"] == "fma"
        self.compiled_collisions = how["collision"] == "compiled"
        self.staged = not libm_exact()
        sizes = np.diff(starts)
        self.pairs = np.zeros((max(int((sizes * (sizes - 1) // 2).sum()), 1), 2), dtype=np.int64)
        self.stages = kernels.Stages(vehicles, starts) if self.staged else None

    def use_staged_path(self) -> None:
        """Run the staged substep even where libm equals NumPy (it gives the same bits; for checking
        and timing on an AVX2 CPU the path an AVX-512 CPU takes)."""
        self.staged = True
        self.stages = kernels.Stages(self.vehicles, self.starts)

    def parameters_changed(self) -> None:
        """Call after the parameters of some roads changed (a reset): rereads the IDM exponents."""
        if self.staged:
            self.stages = kernels.Stages(self.vehicles, self.starts)

    def _arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        return self.vehicles, self.lanes, self.starts, self.fma_dot

    def simulate(self, frames: int, dt: float, after_frame: Callable[[int], None] | None = None) -> None:
        """``frames`` substeps (``Road.act`` + ``Road.step``) of every road; ``after_frame(frame)`` after each."""
        if not self.staged and self.compiled_collisions and after_frame is None:
            kernels.simulate(*self._arrays(), frames, dt, self.pairs, True)  # the policy step in one call
            return
        for frame in range(frames):
            self.substep(dt)
            if after_frame is not None:
                after_frame(frame)

    def substep(self, dt: float) -> None:
        collide = None if self.compiled_collisions else self._collide_objects
        if self.staged:
            assert self.stages is not None
            kernels.substep_staged(*self._arrays(), self.stages, dt, self.pairs, collide)
            return
        count = kernels.simulate(*self._arrays(), 1, dt, self.pairs, collide is None)
        if count and collide is not None:
            collide(self.pairs[:count], dt)

    def _collide_objects(self, pairs: np.ndarray, dt: float) -> None:
        collide_objects(self.objects, self.vehicles, pairs, dt)

    def meta_actions(self, agents: np.ndarray, codes: np.ndarray, target_speeds: np.ndarray) -> None:
        """``MDPVehicle.act(name)`` of the agents: ``agents`` ``(K, N)`` vehicles, ``codes`` ``(K, N)``
        (:data:`META_ACTION_CODES`), ``target_speeds`` ``(K, N, S)``."""
        kernels.meta_actions(*self._arrays(), agents, codes, target_speeds)


class CompiledRoad(Road):
    """A highway-env :class:`Road` whose vehicles the compiled core simulates.

    Same constructor as :class:`Road`. :meth:`pack` copies the placed vehicles into arrays (at
    reset); :meth:`refresh` rereads their dynamic state from the objects (before a policy step, so
    edits to ``road.vehicles`` count); :meth:`simulate` runs the substeps on the arrays and
    writes the state back (:meth:`sync`), so ``road.vehicles`` and rendering see the current vehicles.
    ``act`` / ``step`` (highway-env's per-substep API) run highway-env's own code on the objects.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        ok, reason = compiled_available()
        if not ok:
            raise RuntimeError(f"the compiled simulation is unavailable: {reason}")
        self.lane_list, self.lanes = lane_table(self)
        fast_lane_lookups(self.network, self.lane_list)
        self.packed: list[Any] = []
        self.controlled: list[Any] = []

    def pack(self, controlled: list[Any] | None = None) -> None:
        """Copy every vehicle into the arrays (after placing vehicles).

        :param controlled: the agents' vehicles, in agent order (default: the ``MDPVehicle`` s in road order)
        """
        if self.objects:
            raise ValueError(f"the compiled simulation supports no road objects, got {len(self.objects)}")
        self.packed = list(self.vehicles)
        records = pack_vehicles(self.packed)
        starts = np.array([0, len(self.packed)], dtype=np.int64)
        self.simulation = Simulation(records, self.lanes, starts, self.packed)
        if controlled is None:
            controlled = [v for v, kind in zip(self.packed, records["kind"].tolist()) if kind == KIND_MDP]
        self.controlled = list(controlled)
        index = {id(v): n for n, v in enumerate(self.packed)}
        self.agents = np.array([[index[id(v)] for v in self.controlled]], dtype=np.int64).reshape(1, -1)

    @property
    def records(self) -> np.ndarray:
        """The vehicle records the core simulates (``layout.VEHICLE_DTYPE``), in ``packed`` order."""
        return self.simulation.vehicles

    def refresh(self) -> None:
        """Reread the vehicles' dynamic state from the objects (repack if vehicles were added or removed)."""
        if self.packed != self.vehicles:
            return self.pack(self.controlled)
        refresh_arrays(self.packed, self.records)

    def sync(self) -> None:
        """Write the arrays back into the vehicle objects."""
        sync_vehicles(self.packed, self.records, self.lane_list)

    def meta_actions(self, codes: np.ndarray, target_speeds: np.ndarray) -> None:
        """``MDPVehicle.act(name)`` of every agent (``codes`` ``(N,)``, ``target_speeds`` ``(N, S)``)."""
        self.simulation.meta_actions(self.agents, codes.reshape(1, -1), target_speeds[None])

    def simulate(self, frames: int, dt: float, after_frame: Callable[[int], None] | None = None) -> None:
        """Run ``frames`` substeps of ``dt``, then :meth:`sync`.

        :param after_frame: called with the frame index after each substep, the objects synced
        """
        if self.record_history or after_frame is not None:

            def each_frame(frame: int) -> None:
                self.sync()
                if self.record_history:
                    for v in self.packed:
                        v.history.appendleft(v.create_from(v))
                if after_frame is not None:
                    after_frame(frame)

            self.simulation.simulate(frames, dt, each_frame)
        else:
            self.simulation.simulate(frames, dt)
        self.sync()
