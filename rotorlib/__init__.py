"""rotorlib: finite element rotordynamics with a non-ideal energy source.

`import rotorlib as rl` gives the model (`load_rotor`, `Rotor` and its parts), the verbs
(`assemble`, `campbell`, `critical_speeds`, `run_up`, `spectrogram`), the methods (`HHT`, `RK45`,
`RK4`), the ideal source `PrescribedSpeed`, and `save` / `open` for result datasets.
Importing it changes no global state (no matplotlib, no numba compilation).
"""

from . import project
from ._version import __version__
from .errors import RotorFileError, SolverError
from .fem import Assembly, assemble
from .io import open_dataset as open
from .io import save
from .model import (DOFS, Bearing, Coupling, Damping, Disk, Load, Material, Motor, Rotor, ShaftSegment,
                    Unbalance)
from .rotorfile import load_rotor, rotor_from_dict
from .timefreq import order_map, spectrogram, track_components
from .transient import HHT, RK4, RK45, FreeSpin, PrescribedSpeed, run_up
from .transient.metrics import crossing_summary, lateral_amplitude

__all__ = [
    "__version__", "DOFS", "Assembly", "Bearing", "Coupling", "Damping", "Disk", "Load", "Material", "Motor",
    "Rotor", "RotorFileError", "ShaftSegment", "SolverError", "Unbalance", "assemble", "load_rotor",
    "rotor_from_dict", "HHT", "RK4", "RK45", "FreeSpin", "PrescribedSpeed", "run_up", "spectrogram",
    "order_map", "track_components", "save", "open", "project", "crossing_summary", "lateral_amplitude",
]
