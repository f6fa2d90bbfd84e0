"""The PowerCube CAN layer: frames, driver, safety rules, the tracking loop over the bus and
simulated modules.

>>> import cubearm
>>> from cubearm.can import simulated_bus, run_on_bus, discrete_gains
>>> robot = cubearm.Robot.powercube6()
>>> driver, arm = simulated_bus(robot)          # virtual bus, simulated clock
>>> q0 = arm.positions()
>>> ref = lambda t: (q0, 0 * q0, 0 * q0)
>>> result = run_on_bus(driver, robot, ref, discrete_gains(0.0164), t_end=0.1)
>>> result.completed
True
"""

from . import protocol
from .clock import RealClock, SimClock
from .driver import ModuleInfo, PowerCubeBus, Reply, open_bus
from .errors import CanError, ModuleError, SafetyError, TrajectoryRefused
from .log import FrameLog, FrameRecord, read_csv
from .loop import SCHEMES, STATE_POLLS, ModuleCycleStats, RunResult, discrete_gains, run_on_bus
from .physics import ModuleCommand, PhysicsBackend
from .protocol import Cmd, Config, Frame, Motion, Param, ReplyMatch, ShortState, State
from .safety import SafetyGuard
from .plant_backend import PowerCubeBackend
from .signals import Terminated, halting_signals
from .sim import Fault, SensorNoise, SimulatedArm, simulated_bus
from .supervision import Tolerances
from .validate import MotionCheck, validate_for_motion
from .approach import go_to_start  # noqa: E402  (needs run_on_bus)

__all__ = [
    "protocol",
    "RealClock",
    "SimClock",
    "PowerCubeBus",
    "ModuleInfo",
    "Reply",
    "open_bus",
    "CanError",
    "ModuleError",
    "SafetyError",
    "TrajectoryRefused",
    "FrameLog",
    "FrameRecord",
    "read_csv",
    "run_on_bus",
    "RunResult",
    "ModuleCycleStats",
    "discrete_gains",
    "SCHEMES",
    "STATE_POLLS",
    "Tolerances",
    "MotionCheck",
    "validate_for_motion",
    "go_to_start",
    "Terminated",
    "halting_signals",
    "PowerCubeBackend",
    "ModuleCommand",
    "PhysicsBackend",
    "Cmd",
    "Config",
    "Frame",
    "Motion",
    "Param",
    "ReplyMatch",
    "ShortState",
    "State",
    "SafetyGuard",
    "SimulatedArm",
    "SensorNoise",
    "Fault",
    "simulated_bus",
]
