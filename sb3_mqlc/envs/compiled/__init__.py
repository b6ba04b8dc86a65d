"""The compiled (Numba) simulation core: highway-env's driving rules on arrays, bit-identical to highway-env.

Read it beside highway-env, rule by rule:

========================  ================================================================
module                    highway-env
========================  ================================================================
``layout``                the state: ``Vehicle`` / ``IDMVehicle`` attributes, lanes, parameters
``utils``                 ``highway_env.utils`` (``not_zero``, ``wrap_to_pi``, ``np.clip``, ``np.dot``)
``lane``                  ``road/lane.py``: ``StraightLane.on_lane``, ``is_reachable_from``
``kinematics``            ``vehicle/kinematics.py``: ``clip_actions``, ``step``, ``on_state_update``,
                          ``objects.py``: ``polygon``, ``handle_collisions`` / ``_is_colliding``
``controller``            ``vehicle/controller.py``: ``steering_control``, ``speed_control``,
                          ``MDPVehicle.act(action)``
``behavior``              ``vehicle/behavior.py``: ``acceleration``, ``desired_gap``, ``mobil``,
                          ``change_lane_policy``, ``act``; ``Road.neighbour_vehicles``
``road``                  ``road/road.py``: ``Road.act``, ``Road.step``, a policy step's substeps
``checks``                which NumPy primitives libm reproduces on this machine
``objects``               highway-env's vehicle objects <-> the arrays
``simulation``            :class:`Simulation` (a batch of roads), :class:`CompiledRoad`
========================  ================================================================

Supported scene: one road segment of ``StraightLane`` s along +x (``straight_road_network``), no
road objects, highway-env ``MDPVehicle`` s and IDM drivers (ours, highway-env's ``IDMVehicle``), no
planned routes. The env terms (observation, rewards, masks) are in :mod:`sb3_mqlc.envs.terms`.
"""

from sb3_mqlc.envs.compiled.checks import compiled_available, compiled_primitives, libm_exact
from sb3_mqlc.envs.compiled.simulation import CompiledRoad, Simulation, action_codes

__all__ = ["CompiledRoad", "Simulation", "action_codes", "compiled_available", "compiled_primitives", "libm_exact"]
