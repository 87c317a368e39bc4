"""What leaves naodyn: walks as motions checked against NAO's limits for NAOqi, Webots, CSV and NPZ."""

from naodyn.io.motion import (
    HYP_TOLERANCE,
    LOWER,
    UPPER,
    VELOCITY,
    Motion,
    check_hip_yaw_pitch,
    check_positions,
    commanded,
)
from naodyn.io.naoqi import NAOQI_FORMAT, NaoqiKeys, export_naoqi, naoqi_document, read_naoqi
from naodyn.io.playback import (
    GRID,
    LEAD_IN_SAFETY,
    MIN_LEAD_IN,
    START_POSTURE,
    Playback,
    check_key_limits,
    check_keys,
    check_time_scale,
    lead_in_time,
    play,
    required_time_scale,
)
from naodyn.io.report import FORMATS, ExportReport
from naodyn.io.tables import TABLE_FORMAT, export_csv, export_npz, read_csv, read_npz
from naodyn.io.thinning import DEFAULT_TOLERANCE, check_tolerance, interpolation_error, thin
from naodyn.io.webots import WEBOTS_HEADER, WebotsMotion, export_webots, read_webots

__all__ = [
    "DEFAULT_TOLERANCE",
    "FORMATS",
    "GRID",
    "HYP_TOLERANCE",
    "LEAD_IN_SAFETY",
    "LOWER",
    "MIN_LEAD_IN",
    "NAOQI_FORMAT",
    "START_POSTURE",
    "TABLE_FORMAT",
    "UPPER",
    "VELOCITY",
    "WEBOTS_HEADER",
    "ExportReport",
    "Motion",
    "NaoqiKeys",
    "Playback",
    "WebotsMotion",
    "check_hip_yaw_pitch",
    "check_key_limits",
    "check_keys",
    "check_positions",
    "check_time_scale",
    "check_tolerance",
    "commanded",
    "export_csv",
    "export_naoqi",
    "export_npz",
    "export_webots",
    "interpolation_error",
    "lead_in_time",
    "naoqi_document",
    "play",
    "read_csv",
    "read_naoqi",
    "read_npz",
    "read_webots",
    "required_time_scale",
    "thin",
]
