"""The export formats and what an export wrote (:class:`ExportReport`, printed by ``naodyn export``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from naodyn.io.motion import Motion
from naodyn.io.playback import START_POSTURE, Playback
from naodyn.models.nao_h25 import LEG_JOINTS

#: The export formats: NAOqi JSON, Webots ``.motion``, and the dense motion as a CSV or NPZ table.
FORMATS = ("naoqi", "webots", "csv", "npz")


@dataclass(frozen=True)
class ExportReport:
    """What an export wrote: path, format, dense sample count and duration (s; naoqi/webots: the played motion, on
    the 1 ms grid, lead-in included; csv/npz: the motion's samples); for naoqi/webots also the key counts by joint
    (webots: one count of pose rows, "all"), the lead-in (s), the time scale and its mode, the largest
    interpolation error and the tolerance (rad)."""

    path: Path
    format: str
    samples: int
    duration: float
    key_counts: dict[str, int] = field(default_factory=dict)
    lead_in: float | None = None
    time_scale: float | None = None
    time_scale_mode: str | None = None
    max_error: float | None = None
    tolerance: float | None = None

    @classmethod
    def of_motion(cls, path: Path, format: str, motion: Motion) -> ExportReport:
        """The report of a dense table (csv, npz): the motion's samples and duration."""
        return cls(path, format, len(motion.t), float(motion.t[-1] - motion.t[0]))

    @classmethod
    def of_playback(
        cls, path: Path, format: str, pb: Playback, key_counts: dict[str, int], max_error: float, tolerance: float
    ) -> ExportReport:
        """The report of thinned keys (naoqi, webots) of a playback."""
        return cls(
            path,
            format,
            len(pb.tau),
            float(pb.tau[-1]),
            key_counts,
            pb.lead_in,
            pb.time_scale,
            pb.time_scale_mode,
            max_error,
            tolerance,
        )

    def summary(self) -> list[str]:
        """Lines for the command line."""
        lines = [f"wrote {self.path} ({self.format}): {self.samples} samples, {self.duration:.3f} s"]
        if self.key_counts:
            counts = list(self.key_counts.values())
            keys = (
                f"{counts[0]} poses for all {len(LEG_JOINTS)} joints"
                if self.format == "webots"
                else f"{sum(counts)} keys ({min(counts)}-{max(counts)} per joint, {len(counts)} joints)"
            )
            lines.append(
                f"  {keys}; interpolation error {self.max_error:.2e} rad <= tolerance {self.tolerance:.1e} "
                "rad (piecewise-linear model)"
            )
            lines.append(
                f"  lead-in {self.lead_in:.3f} s from {START_POSTURE}; time scale {self.time_scale:g} "
                f"({self.time_scale_mode})"
            )
        return lines


__all__ = ["FORMATS", "ExportReport"]
