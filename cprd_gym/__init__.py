"""cprd-gym: the CPR-D cable-suspended camera robot as a physics package and Gymnasium benchmark."""

from .disturbances import Disturbance
from .params import CPRDParams, paper_params
from .simulator import ControllerConfig, Safety, build_system, run, simulate
from .trajectory import Move, Trajectory, paper_line, random_point_to_point

__version__ = "0.1.0"

__all__ = [
    "CPRDParams",
    "ControllerConfig",
    "Disturbance",
    "Move",
    "Safety",
    "Trajectory",
    "build_system",
    "paper_line",
    "paper_params",
    "random_point_to_point",
    "run",
    "simulate",
]
