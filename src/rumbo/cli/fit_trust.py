"""The options of ``rumbo fit`` that make a fit trustworthy on bad data.

``--robust [LOSS]``, ``--method auto``, ``--inclination`` and ``--uncertainty``; kept
apart from :mod:`rumbo.cli.fit` so that command stays a short list of options.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..fit import make_calibrator
from ..fit.robust import LOSSES
from ..guidance import MethodChoice, choose_method
from ..quality import Quality
from ..trust import UNCERTAINTY_METHODS, TrustReport, assess_fit

__all__ = ["add_trust_arguments", "fit_and_assess", "format_trust"]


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


def fit_and_assess(
    args: argparse.Namespace,
    samples: np.ndarray,
    settings: dict[str, Any],
    *,
    accelerometer: np.ndarray | None = None,
    time: np.ndarray | None = None,
    inclination_deg: float | None = None,
    moments: Any = None,
) -> tuple[Any, Quality]:
    """Fit ``args.method`` (choosing it for ``auto``) with ``settings`` to raw ``samples``
    and assess the result (``inclination_deg`` for the expected heading error).
    ``moments``: those of the whole log when ``samples`` is its thinned copy (a streamed log).

    Floating-point warnings are silenced: on absurd input (values near the float range,
    identical samples) numpy warns about overflow on the way to the specific error the
    checks raise, and the user should see only that error's one line.
    """
    with np.errstate(all="ignore"):
        return _fit_and_assess(args, samples, settings, accelerometer, time, inclination_deg, moments)


def _fit_and_assess(
    args: argparse.Namespace,
    samples: np.ndarray,
    settings: dict[str, Any],
    accelerometer: np.ndarray | None,
    time: np.ndarray | None,
    inclination_deg: float | None,
    moments: Any = None,
) -> tuple[Any, Quality]:
    if args.robust:
        settings = {**settings, "robust": args.robust}
    choice: MethodChoice | None = None
    method = args.method
    if method == "auto":
        choice = choose_method(samples, **{k: v for k, v in settings.items() if k == "robust"})
        method = choice.method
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
    )
    return calibrator, quality


def format_trust(report: TrustReport, raw_units: str = "counts", *, heading: bool = True) -> str:
    """Text lines for the trust findings of ``rumbo fit`` (offsets in ``raw_units``;
    ``heading=False`` for an accelerometer, which has no heading error)."""
    uncertainty = report.uncertainty
    lines = []
    if report.method_choice is not None:
        lines.append(f"method auto       chose {report.method_choice.method}: {report.method_choice.reason}")
    lines.append(f"rejected          {report.rejected_fraction:.1%} of the samples (set aside as disturbed)")
    offset = "  ".join(f"{value:.3g}" for value in uncertainty.offset_std)
    lines.append(
        f"offset std        {offset}   [{raw_units}] ({uncertainty.offset_std_percent:.2g}% of the field, "
        f"{uncertainty.method})"
    )
    if not heading:
        pass
    elif report.heading_error_deg is None:
        lines.append("heading error     unknown: give --inclination DEG (or log an accelerometer)")
    else:
        lines.append(
            f"heading error     {report.heading_error_deg:.2f} deg RMS from the calibration alone at inclination "
            f"{report.inclination_deg:.1f} deg ({report.inclination_source})"
        )
    return "\n".join(lines)
