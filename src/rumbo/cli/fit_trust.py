"""The options of ``rumbo fit`` that make a fit trustworthy on bad data.

``--robust [LOSS]``, ``--method auto``, ``--fix-radius``, ``--inclination`` and
``--uncertainty``; kept apart from :mod:`rumbo.cli.fit` so that command stays a short list
of options.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..conventions import FIELD_UNITS, unit_scale
from ..errors import InputError
from ..fit import make_calibrator
from ..fit.robust import LOSSES
from ..guidance import MethodChoice, choose_method
from ..quality import Quality
from ..trust import UNCERTAINTY_METHODS, TrustReport, assess_fit
from .common import parse_field_strength

__all__ = ["add_trust_arguments", "field_magnitude", "fit_and_assess", "format_trust"]

#: ``--fix-radius`` given without a value: the magnitude of --field or --location/--date.
FROM_REFERENCE = "reference"


def add_trust_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--robust``, ``--inclination`` and ``--uncertainty`` to ``rumbo fit``."""
    parser.add_argument(
        "--robust",
        nargs="?",
        const="biweight",
        choices=LOSSES,
        metavar="LOSS",
        help="down-weight samples off the ellipsoid (near a magnet, steel, wires) by re-weighted least squares; "
        f"LOSS is one of {', '.join(LOSSES)} (default biweight, which rejects outright)",
    )
    parser.add_argument(
        "--fix-radius",
        nargs="?",
        const=FROM_REFERENCE,
        metavar="X[UNIT]",
        help="hold the fitted field's radius at the known magnitude (from --field or --location/--date, or a value "
        "like 23.06uT): resolves offset and scale on partial coverage (a vehicle that only tilts); needs a log in a "
        "field unit (see --units); --method auto weighs these models by itself when the field is known",
    )
    parser.add_argument(
        "--inclination",
        type=float,
        metavar="DEG",
        help="the site's magnetic inclination in degrees, for the expected heading error "
        "(default: measured with the accelerometer, when the log has one)",
    )
    parser.add_argument(
        "--uncertainty",
        choices=UNCERTAINTY_METHODS,
        default="jacobian",
        help="how the parameter uncertainty is estimated (default: jacobian; bootstrap refits 100 resampled logs)",
    )


def field_magnitude(
    fix_radius: str | None, field_vector: np.ndarray | None, field_units: str, raw_units: str
) -> tuple[float | None, float | None]:
    """(radius to fix or None, known magnitude or None), both in ``raw_units``.

    The magnitude is known when the log is in a field unit and ``--field``/``--location``
    gave the field (in ``field_units``) or ``--fix-radius`` a value; ``--fix-radius`` on a
    log in counts (or any unit that is not a field's) is refused.
    """
    physical = raw_units in FIELD_UNITS
    if fix_radius is not None and not physical:
        raise InputError(
            f"--fix-radius needs the log in a field unit (uT, gauss, ...), but it is in {raw_units}: the World "
            "Magnetic Model's magnitude says nothing about counts; declare the log's unit with --units if it is "
            "one, or fit without --fix-radius"
        )
    magnitude = None
    if physical and field_vector is not None:
        magnitude = float(np.linalg.norm(field_vector)) * unit_scale(field_units, raw_units)
    if fix_radius not in (None, FROM_REFERENCE):
        value, unit = parse_field_strength(fix_radius, raw_units, option="--fix-radius")
        magnitude = float(value) * unit_scale(unit, raw_units)
    if fix_radius is not None and magnitude is None:
        raise InputError(
            "--fix-radius needs the field's magnitude: give --location LAT,LON --date YYYY-MM-DD, --field N,E,D, "
            "or a value like --fix-radius 23.06uT"
        )
    if magnitude is not None and not (np.isfinite(magnitude) and magnitude > 0):
        raise InputError(f"the field's magnitude must be positive; got {magnitude:g} {raw_units}")
    return (magnitude if fix_radius is not None else None), magnitude


def fit_and_assess(
    args: argparse.Namespace,
    samples: np.ndarray,
    settings: dict[str, Any],
    *,
    accelerometer: np.ndarray | None = None,
    time: np.ndarray | None = None,
    inclination_deg: float | None = None,
    moments: Any = None,
    known_radius: float | None = None,
) -> tuple[Any, Quality]:
    """Fit ``args.method`` (choosing it for ``auto``) with ``settings`` to raw ``samples``
    and assess the result (``inclination_deg`` for the expected heading error;
    ``known_radius``, the field magnitude in the raw unit, for the radius-fixed candidates
    of ``auto`` and of the advice). ``moments``: those of the whole log when ``samples`` is
    its thinned copy (a streamed log).

    Floating-point warnings are silenced: on absurd input (values near the float range,
    identical samples) numpy warns about overflow on the way to the specific error the
    checks raise, and the user should see only that error's one line.
    """
    with np.errstate(all="ignore"):
        return _fit_and_assess(args, samples, settings, accelerometer, time, inclination_deg, moments, known_radius)


def _fit_and_assess(
    args: argparse.Namespace,
    samples: np.ndarray,
    settings: dict[str, Any],
    accelerometer: np.ndarray | None,
    time: np.ndarray | None,
    inclination_deg: float | None,
    moments: Any,
    known_radius: float | None,
) -> tuple[Any, Quality]:
    if args.robust:
        settings = {**settings, "robust": args.robust}
    choice: MethodChoice | None = None
    method = args.method
    if method == "auto":
        if settings.get("known_radius") is not None:
            raise InputError("--method auto already weighs the radius-fixed models when the field is known; drop --fix-radius")
        robust = {k: v for k, v in settings.items() if k == "robust"}
        choice = choose_method(samples, known_radius=known_radius, **robust)
        method = choice.method
        settings = {**settings, "known_radius": choice.known_radius}
    calibrator = make_calibrator(method, **settings)
    calibrator = calibrator.fit(samples) if moments is None else calibrator.fit(samples, moments=moments)
    quality = assess_fit(
        calibrator,
        samples,
        accelerometer=accelerometer,
        time=time,
        inclination_deg=inclination_deg,
        uncertainty=args.uncertainty,
        method_choice=choice,
        known_radius=known_radius,
    )
    return calibrator, quality


def format_trust(report: TrustReport, raw_units: str = "counts", *, heading: bool = True) -> str:
    """Text lines for the trust findings of ``rumbo fit`` (offsets in ``raw_units``;
    ``heading=False`` for an accelerometer, which has no heading error)."""
    uncertainty = report.uncertainty
    lines = []
    if report.method_choice is not None:
        lines.append(f"method auto       chose {report.method_choice.label}: {report.method_choice.reason}")
    lines.append(f"rejected          {report.rejected_fraction:.1%} of the samples (set aside as disturbed)")
    if uncertainty is not None:  # a calibration judged on a log it was not fitted to has none
        offset = "  ".join(f"{value:.3g}" for value in uncertainty.offset_std)
        lines.append(
            f"offset std        {offset}   [{raw_units}] ({uncertainty.offset_std_percent:.2g}% of the field, "
            f"{uncertainty.method})"
        )
    if not heading or uncertainty is None:
        pass
    elif report.heading_error_deg is None:
        lines.append("heading error     unknown: give --inclination DEG (or log an accelerometer)")
    else:
        lines.append(
            f"heading error     {report.heading_error_deg:.2f} deg RMS from the calibration alone at inclination "
            f"{report.inclination_deg:.1f} deg ({report.inclination_source})"
        )
    return "\n".join(lines)
