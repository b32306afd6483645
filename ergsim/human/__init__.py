"""The human co-worker of the paper's dynamic-obstacle experiments (Sec. V-E).

Marker traces (keyframes, CSV, C3D as Vicon Nexus writes it), what a motion-capture consumer
sees of occluded markers, and the body model: a head sphere and arm cylinders on markers.
"""

from ergsim.human.body import (
    HeadPart,
    LowerArmPart,
    Part,
    PartGeometry,
    UpperArmPart,
    part_geometry,
    part_markers,
)
from ergsim.human.trace import (
    MarkerTrace,
    TraceError,
    keyframe_trace,
    read_c3d_trace,
    read_csv_trace,
    write_c3d_trace,
    write_csv_trace,
)
from ergsim.human.tracking import MarkerTracker, TrackingEvent

__all__ = [
    "HeadPart",
    "LowerArmPart",
    "MarkerTrace",
    "MarkerTracker",
    "Part",
    "PartGeometry",
    "TraceError",
    "TrackingEvent",
    "UpperArmPart",
    "keyframe_trace",
    "part_geometry",
    "part_markers",
    "read_c3d_trace",
    "read_csv_trace",
    "write_c3d_trace",
    "write_csv_trace",
]
