"""``mdhcal simulate``: flags -> :class:`mdhcal.workflow.SimulateOptions` -> :func:`mdhcal.simulate` -> the CSV."""

from __future__ import annotations

import argparse

import numpy as np

from .._file_kinds import SIMULATED
from ..model.compliance import SIMULATOR_COMPLIANCE
from ..units import DEG, MM
from ..workflow import SimulateOptions, simulate, tracker_pose
from ._common import load_model_noted
from ._model import OptionError
from ._outputs import write_output

_TRACKER_OPTIONS = ("tracker_mm", "tracker_yaw_deg", "tracker_tilt_deg")
_PER_MILLION = 1e-6  # ppm -> 1, urad -> rad


def run(args: argparse.Namespace) -> int:
    model = load_model_noted(args.model)
    simulation = simulate(model, args.poses, options=_options(args))
    where, info = write_output(args.output, simulation.csv_text(), kind=SIMULATED, force=args.force)
    print(simulation.summary(where), file=info)
    return 0


def _options(args: argparse.Namespace) -> SimulateOptions:
    """The library's options of the flags (mm, deg, ppm, urad -> SI); it refuses those that do not fit together."""
    ppm = _PER_MILLION
    return SimulateOptions(
        errors=args.errors,
        noise=args.noise_mm * MM,
        seed=args.seed,
        target_offsets=None if args.target_offset_mm is None else np.array(args.target_offset_mm, dtype=float) * MM,
        spheres=args.spheres,
        split=args.split,
        transform_tracker_to_base=_tracker(args),
        missing=args.missing,
        n_outliers=args.outliers,
        payloads_kg=tuple(args.payloads or ()),
        compliance=SIMULATOR_COMPLIANCE if args.compliance else None,
        payload_com=None if args.payload_com_mm is None else np.array(args.payload_com_mm) * MM,
        mass_factors=args.mass_factor,
        scale=None if args.scale_ppm is None else tuple(v * ppm for v in args.scale_ppm),
        temperature_range_c=args.temp_range_c,
        validation_temperature_c=args.validation_temp_c,
        thermal_lengths=None if args.thermal_ppm_k is None else tuple(v * ppm for v in args.thermal_ppm_k),
        thermal_joints=(args.thermal_urad_k or 0.0) * ppm,
        orientation_sigma=None if args.sigma_deg is None else args.sigma_deg * DEG,
        harmonic=None if args.harmonic_urad is None else {k: v * ppm for k, v in args.harmonic_urad.items()},
    )


def _tracker(args: argparse.Namespace) -> np.ndarray | None:
    """The tracker-to-base transform of --frame tracker and --tracker-*, shape (4, 4); None: base-frame data."""
    given = [name for name in _TRACKER_OPTIONS if getattr(args, name) is not None]
    if args.frame != "tracker":
        if given:
            raise OptionError(f"--{given[0].replace('_', '-')}", "needs --frame tracker")
        return None
    return tracker_pose(args.tracker_mm, args.tracker_yaw_deg, args.tracker_tilt_deg)  # None: the default
