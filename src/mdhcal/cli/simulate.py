"""``mdhcal simulate``: write simulated laser-tracker data (CSV)."""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

import numpy as np

from .._file_kinds import SIMULATED
from ..exceptions import InputError
from ..model.compliance import SIMULATOR_COMPLIANCE
from ..simulation import load_errors, tracker_position
from ..units import DEG, MM, MM_PER_M
from ..workflow.simulating import (
    DEFAULT_SPHERE_OFFSETS_MM,
    TRACKER_TILT_DEG,
    TRACKER_YAW_DEG,
    SimulateOptions,
    simulate,
    tracker_pose,
)
from ._common import (
    FRAMES,
    add_model,
    add_offset,
    count,
    finite,
    fraction,
    load_model_noted,
    mm_triple,
    non_negative,
    payload_list,
    positive_int,
    seed,
    subparser,
)
from ._model import OptionError
from ._outputs import check_output, is_stdio
from ._thermal_flags import EPILOG as THERMAL_EPILOG
from ._thermal_flags import add_thermal_flags, thermal_effects, thermal_option_error, thermal_options

_COMPLIANCE_TEXT = ", ".join(f"c{j} = {c:g}" for j, c in sorted(SIMULATOR_COMPLIANCE.items()))
_TRACKER_OPTIONS = ("tracker_mm", "tracker_yaw_deg", "tracker_tilt_deg")
_EFFECT_OPTIONS = {"missing": "--missing", "n_outliers": "--outliers", "orientation_sigma": "--sigma-deg"}
_SIGMA_DEG_HELP = "a 6-DoF probe: also write each pose's orientation (qw..qz, sigma_deg), noise per axis [deg]"
_EFFECT_REASONS = {"missing": "needs --spheres 2 or more (every pose keeps at least one sphere)"}
# tracker_pose()'s
_DEFAULT_TRACKER_MM = ", ".join(f"{v * MM_PER_M:.0f}" for v in tracker_position(yaw_deg=TRACKER_YAW_DEG))


_DESCRIPTION = (
    "Simulate a robot with known MD-H errors measured by a laser tracker, and write the data in the "
    "measurement CSV format (q1_deg..q6_deg, x_mm, y_mm, z_mm or x1_mm.. per sphere, sigma_mm, pose, [set], "
    "[payload_kg]). Real-cell effects on request: tracker frame, several spheres, empty cells, outlier poses, "
    "payloads and joint deflection."
)

_EPILOG = (
    "--errors FILE: YAML or JSON mapping MD-H error names to values in mm / deg, e.g.\n"
    "  dd2: 0.208\n  dtheta3: -0.102\n"
    "(names not given are 0), or a calibration.yaml (its identified values).\n"
    "--split: N identification rows then N validation rows (2N in all, 'set' column).\n"
    "--frame tracker: the points are written in the tracker frame ('# frame: tracker'), the tracker head\n"
    f"  at --tracker-mm in the base frame (default {_DEFAULT_TRACKER_MM} mm: 4 m from the base axis at azimuth\n"
    "  yaw + 30 deg, 0.5 m high), turned by --tracker-yaw-deg about the base z axis and tilted by\n"
    "  --tracker-tilt-deg; the true transform is written as a comment.\n"
    "--spheres N: N target spheres (default offsets, or one --target-offset-mm per sphere);\n"
    "  --missing F leaves a fraction F of the sphere cells empty (every pose keeps one sphere).\n"
    "--outliers K: K identification poses get a gross error of 1-3 mm; their ids are written in a\n"
    "  '# outliers: ...' comment, to check against the flags of 'mdhcal identify --loss huber'.\n"
    "--payloads 0,105,210: the poses take these payloads in turn (payload_kg column).\n"
    f"--compliance: the joints sag under gravity and payload, dq = -c tau, with {_COMPLIANCE_TEXT}\n"
    "  rad/(N m) (stiffness 20 and 10 MN m/rad; about 2 mm at the flange at full reach with 210 kg);\n"
    "  identify them with 'mdhcal identify --compliance 2,3' (or, without the masses, --gravity 2,3).\n"
    "--mass-factor 1.3,0.7,...: with --compliance, the true link masses are the model file's times these\n"
    "  (one factor for all links, or one per link): a model whose masses are wrong.\n"
    "--scale-ppm 200,200,200: joint transmission errors s1, s2, ... [ppm], the arm turns by (1 + s) q;\n"
    "  identify them with 'mdhcal identify --params kinematic,scale'.\n"
    f"{THERMAL_EPILOG}"
    "--harmonic-urad h2_s2=40,h3_c1=-30: harmonic joint errors [urad], dq_j = h_s1 sin q_j + h_c1 cos q_j\n"
    "  + h_s2 sin 2q_j + h_c2 cos 2q_j (reducer cyclic errors, a counterbalance); a joint angle, so urad,\n"
    "  not um (the flange moves by the amplitude times the lever arm, which changes with the pose);\n"
    "  identify them with 'mdhcal identify --params kinematic,harmonic' or '--select cv'.\n"
    "The file starts with '# simulated by mdhcal' and '# target_offset_mm: X, Y, Z', which\n"
    "'mdhcal identify' reads. An existing file is only replaced if mdhcal simulated it (or with --force);\n"
    "a symbolic link never is. -o -: the CSV goes to standard output, the other lines to stderr.\n\n"
    "examples:\n  mdhcal simulate --poses 50 --split -o data.csv\n"
    "  mdhcal simulate --poses 40 --split --frame tracker --spheres 3 --missing 0.1 --outliers 3 -o cell.csv"
)


def add(sub, common) -> None:
    p = subparser(
        sub,
        common,
        "simulate",
        "write simulated laser-tracker data (CSV)",
        _DESCRIPTION,
        _EPILOG,
    )
    p.add_argument(
        "--poses", metavar="N", type=positive_int, required=True, help="number of poses (per set with --split)"
    )
    p.add_argument(
        "--errors",
        metavar="table5|random|FILE",
        default="table5",
        help="true MD-H errors: the paper's Table 5 (default), random (0.5 mm / 0.05 deg std), or a file",
    )
    p.add_argument(
        "--noise-mm", metavar="S", type=non_negative, default=0.01, help="tracker noise std per axis [mm] (0.01)"
    )
    p.add_argument("--sigma-deg", metavar="S", type=finite, help=_SIGMA_DEG_HELP)
    p.add_argument("--seed", metavar="K", type=seed, default=0, help="seed of errors, poses and noise (default 0)")
    add_offset(p, f"default {', '.join(f'{v:g}' for v in DEFAULT_SPHERE_OFFSETS_MM[0])} (more spheres: see below)")
    p.add_argument("--spheres", metavar="N", type=positive_int, help="number of target spheres (default 1)")
    p.add_argument("--split", action="store_true", help="write N identification and N validation rows")
    p.add_argument("--frame", choices=FRAMES, default="base", help="frame of the written points (default base)")
    p.add_argument("--tracker-mm", metavar="X,Y,Z", type=mm_triple, help="tracker head in the base frame [mm]")
    p.add_argument(
        "--tracker-yaw-deg", metavar="A", type=finite, help=f"tracker yaw [deg] (default {TRACKER_YAW_DEG:g})"
    )
    p.add_argument(
        "--tracker-tilt-deg", metavar="B", type=finite, help=f"tracker tilt [deg] (default {TRACKER_TILT_DEG:g})"
    )
    p.add_argument("--missing", metavar="F", type=fraction, default=0.0, help="fraction of sphere cells left empty")
    p.add_argument("--outliers", metavar="K", type=count, default=0, help="identification poses corrupted by 1-3 mm")
    p.add_argument("--payloads", metavar="KG,..", type=payload_list, help="payloads [kg] the poses are spread over")
    p.add_argument("--compliance", action="store_true", help=f"joint deflection: {_COMPLIANCE_TEXT} rad/(N m)")
    p.add_argument(
        "--payload-com-mm",
        metavar="X,Y,Z",
        type=mm_triple,
        help="payload centre of mass in the flange frame [mm] (default 0,0,0; give the same to 'identify')",
    )
    p.add_argument(
        "--mass-factor",
        metavar="F,..",
        type=_factors,
        help="true link masses = the model's times F (one, or one per link; needs --compliance)",
    )
    p.add_argument(
        "--scale-ppm", metavar="S1,..", type=_ppm_list, help="joint transmission errors [ppm] of joints 1, 2, ..."
    )
    add_thermal_flags(p)
    p.add_argument("--harmonic-urad", metavar="H=V,..", type=_harmonic_list, help="harmonic joint errors [urad]")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="the CSV file to write ('-': stdout)")
    p.add_argument("--force", action="store_true", help="replace FILE even if mdhcal did not simulate it")
    add_model(p)
    p.set_defaults(handler=run)


def _factors(text: str) -> tuple[float, ...]:
    """``1.3,0.7``: mass factors, each finite and > 0."""
    values = _float_list(text)
    if not values or min(values) <= 0.0:
        raise argparse.ArgumentTypeError(f"expected mass factors > 0 such as 1.3,0.7, got {text!r}")
    return values


def _ppm_list(text: str) -> tuple[float, ...]:
    """``200,-150,200``: one transmission error per joint from joint 1 [ppm], each within 10^5."""
    values = _float_list(text)
    if not values or max(abs(v) for v in values) > 1e5:
        raise argparse.ArgumentTypeError(f"expected scale errors in ppm such as 200,-150,200, got {text!r}")
    return values


def _harmonic_list(text: str) -> dict[str, float]:
    """``h2_s2=40,h3_c1=-30``: harmonic term -> amplitude [urad], each finite and within 10^4 urad."""
    out = {}
    for item in text.replace(" ", "").split(","):
        name, _, value = item.partition("=")
        amplitude = _float_list(value)
        if not re.fullmatch(r"h[1-9]\d*_[sc][12]", name) or len(amplitude) != 1 or abs(amplitude[0]) > 1e4:
            raise argparse.ArgumentTypeError(
                f"expected harmonic errors in urad such as h2_s2=40,h3_c1=-30, got {text!r}"
            )
        out[name] = amplitude[0]
    return out


def _float_list(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.replace(" ", "").split(","))
    except ValueError:
        return ()
    return values if all(math.isfinite(v) for v in values) else ()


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
        effects.append(f"joint compliance {_COMPLIANCE_TEXT} rad/(N m)")
    if args.mass_factor:
        effects.append(f"true masses x {', '.join(f'{v:g}' for v in args.mass_factor)}")
    if args.scale_ppm:
        effects.append(f"joint scale errors {', '.join(f'{v:g}' for v in args.scale_ppm)} ppm")
    if args.harmonic_urad:
        effects.append(f"harmonic joint errors {', '.join(f'{k} {v:g}' for k, v in args.harmonic_urad.items())} urad")
    return effects + thermal_effects(args)
