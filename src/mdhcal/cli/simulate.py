"""``mdhcal simulate``: write simulated laser-tracker data (CSV)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from .._file_kinds import SIMULATED
from ..exceptions import InputError
from ..model.compliance import SIMULATOR_COMPLIANCE
from ..simulation import load_errors
from ..units import DEG, MM
from ..workflow.simulating import (
    DEFAULT_SPHERE_OFFSETS_MM,
    TRACKER_TILT_DEG,
    TRACKER_YAW_DEG,
    SimulateOptions,
    simulate,
    tracker_pose,
)
from ._common import (
    load_model_noted,
)
from ._model import OptionError
from ._outputs import check_output, is_stdio
from ._thermal_flags import thermal_effects, thermal_option_error, thermal_options
from .flags.simulate import COMPLIANCE_TEXT

_TRACKER_OPTIONS = ("tracker_mm", "tracker_yaw_deg", "tracker_tilt_deg")


_EFFECT_OPTIONS = {"missing": "--missing", "n_outliers": "--outliers", "orientation_sigma": "--sigma-deg"}
_EFFECT_REASONS = {"missing": "needs --spheres 2 or more (every pose keeps at least one sphere)"}


def _joint_effects(args: argparse.Namespace, n_joints: int) -> dict:
    """simulate_data's ``mass_factors``, ``scale`` and ``harmonic`` from --mass-factor, --scale-ppm, --harmonic-urad."""
    out: dict = {"mass_factors": None, "scale": None, "harmonic": None}
    if args.mass_factor is not None:
        if not args.compliance:
            raise OptionError("--mass-factor", "needs --compliance (the masses only matter for the deflection)")
        if len(args.mass_factor) not in (1, n_joints):
            raise OptionError("--mass-factor", f"give one factor or {n_joints} (one per link)")
        out["mass_factors"] = args.mass_factor[0] if len(args.mass_factor) == 1 else args.mass_factor
    if args.scale_ppm is not None:
        if len(args.scale_ppm) > n_joints:
            raise OptionError("--scale-ppm", f"{len(args.scale_ppm)} values but the model has {n_joints} joints")
        out["scale"] = {j + 1: v * 1e-6 for j, v in enumerate(args.scale_ppm) if v != 0.0}
    if args.harmonic_urad is not None:
        beyond = [name for name in args.harmonic_urad if int(name[1:].split("_")[0]) > n_joints]
        if beyond:
            raise OptionError("--harmonic-urad", f"{beyond[0]} is for a joint the model ({n_joints} joints) lacks")
        out["harmonic"] = {name: v * 1e-6 for name, v in args.harmonic_urad.items()}
    return out


def _offsets(args: argparse.Namespace) -> list[tuple[float, float, float]]:
    given = args.target_offset_mm
    n = args.spheres or (len(given) if given else 1)
    if given:
        if len(given) != n:
            raise OptionError("--target-offset-mm", f"--spheres {n} needs {n} offsets, {len(given)} given")
        return given
    if n > len(DEFAULT_SPHERE_OFFSETS_MM):
        limit = len(DEFAULT_SPHERE_OFFSETS_MM)
        raise OptionError("--spheres", f"more than {limit} spheres need one --target-offset-mm each")
    return list(DEFAULT_SPHERE_OFFSETS_MM[:n])


def _tracker(args: argparse.Namespace):
    given = [name for name in _TRACKER_OPTIONS if getattr(args, name) is not None]
    if args.frame != "tracker":
        if given:
            raise OptionError(f"--{given[0].replace('_', '-')}", "needs --frame tracker")
        return None
    yaw = TRACKER_YAW_DEG if args.tracker_yaw_deg is None else args.tracker_yaw_deg
    tilt = TRACKER_TILT_DEG if args.tracker_tilt_deg is None else args.tracker_tilt_deg
    return tracker_pose(args.tracker_mm, yaw, tilt)


def run(args: argparse.Namespace) -> int:
    model = load_model_noted(args.model)
    offsets = _offsets(args)
    transform = _tracker(args)
    if args.payload_com_mm is not None and not args.compliance:
        raise OptionError("--payload-com-mm", "needs --compliance (the payload only matters for the deflection)")
    if thermal_option_error(args):
        raise OptionError(*thermal_option_error(args))
    errors = args.errors if args.errors in ("table5", "random") else load_errors(args.errors, model.table)
    options = SimulateOptions(
        errors,
        args.noise_mm * MM,
        args.seed,
        np.array(offsets, dtype=float) * MM,
        args.split,
        transform,
        args.missing,
        args.outliers,
        tuple(args.payloads or ()),
        SIMULATOR_COMPLIANCE if args.compliance else None,
        np.array(args.payload_com_mm or (0.0, 0.0, 0.0)) * MM,
        **_joint_effects(args, model.table.n_joints),
        **thermal_options(args),
        orientation_sigma=None if args.sigma_deg is None else args.sigma_deg * DEG,
    )
    try:
        simulation = simulate(model, args.poses, options=options)
    except InputError as err:
        if err.path is None and err.field in _EFFECT_OPTIONS:
            raise OptionError(_EFFECT_OPTIONS[err.field], _EFFECT_REASONS.get(err.field, err.reason)) from err
        raise
    source = args.errors if args.errors in ("table5", "random") else Path(args.errors).name
    rows = f"{args.poses} identification + {args.poses} validation poses" if args.split else f"{args.poses} poses"
    effects = _effects(args, len(offsets))
    description = f"errors {source}, {rows}, noise {args.noise_mm:g} mm, seed {args.seed}, model {model.table.name}"
    description += "".join(f", {e}" for e in effects)
    if is_stdio(args.output):
        sys.stdout.write(simulation.csv_text(description))
        sys.stdout.flush()
        path = None
    else:
        rules = {"kind": SIMULATED, "force": args.force}
        path = check_output(args.output, **rules)
        path = simulation.save(path, description=description, force=True)  # checked: the refusal names --force
    info = sys.stderr if path is None else sys.stdout  # with '-o -' stdout holds the CSV alone
    where = "the CSV to standard output" if path is None else path
    print(
        f"wrote {where}: {len(simulation.data)} rows ({rows}), errors {source}, noise {args.noise_mm:g} mm", file=info
    )
    if effects:
        print(f"  {'; '.join(effects)}", file=info)
    if simulation.outliers:
        print(f"  outlier poses (see the '# outliers' comment): {', '.join(simulation.outliers)}", file=info)
    return 0


def _effects(args: argparse.Namespace, n_spheres: int) -> list[str]:
    effects = []
    if n_spheres > 1:
        effects.append(f"{n_spheres} spheres")
    if args.missing:
        effects.append(f"{args.missing:.0%} of the sphere cells empty")
    if args.frame == "tracker":
        effects.append("tracker frame")
    if args.sigma_deg is not None:
        effects.append(f"6-DoF probe orientation, noise {args.sigma_deg:g} deg")
    if args.outliers:
        effects.append(f"{args.outliers} outlier poses (1-3 mm)")
    if args.payloads:
        effects.append(f"payloads {', '.join(f'{v:g}' for v in args.payloads)} kg")
    if args.compliance:
        effects.append(f"joint compliance {COMPLIANCE_TEXT} rad/(N m)")
    if args.mass_factor:
        effects.append(f"true masses x {', '.join(f'{v:g}' for v in args.mass_factor)}")
    if args.scale_ppm:
        effects.append(f"joint scale errors {', '.join(f'{v:g}' for v in args.scale_ppm)} ppm")
    if args.harmonic_urad:
        effects.append(f"harmonic joint errors {', '.join(f'{k} {v:g}' for k, v in args.harmonic_urad.items())} urad")
    return effects + thermal_effects(args)
