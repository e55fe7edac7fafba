"""Can this fit be trusted? The quality numbers plus everything a bad log can hide.

:func:`assess_fit` evaluates a fitted calibrator on its samples: the seed's quality
numbers (:func:`rumbo.assess.quality.assess`), then the share of samples the robust fit set
aside, disturbances and defects (:mod:`rumbo.assess.diagnostics`), the parameters' uncertainty
and the heading error it implies (:mod:`rumbo.fit.uncertainty`, :mod:`rumbo.assess.uncertainty`), and the orientations the
recording never visited (:mod:`rumbo.fit.select`). Each problem becomes a warning that
says what to do, and the verdict is the worst grade of all. :func:`assess_calibration`
does the same for a calibration made elsewhere, judged on a new log: everything but the
fit's own uncertainty, which only the fit's samples have.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validate import as_vectors
from ..errors import InputError, RumboError
from ..fit.models import Model, model_of, model_of_calibration
from ..fit.uncertainty import Uncertainty, bootstrap_covariance, fit_uncertainty
from ..model import Calibration
from .diagnostics import Finding, diagnose, dip_angles_deg, usable_accelerometer
from .directions import VISITED_SHARE, MissingDirection, missing_directions
from .grading import VERDICTS, grade
from .quality import Quality, assess
from .uncertainty import expected_heading_error

__all__ = [
    "TrustReport",
    "assess_fit",
    "assess_calibration",
    "needs_advice",
    "with_safer_method",
    "UNCERTAINTY_METHODS",
]

if TYPE_CHECKING:  # the type only: assessment does not choose models
    from ..fit.select import MethodChoice

UNCERTAINTY_METHODS = ("jacobian", "bootstrap")


@dataclasses.dataclass(frozen=True, eq=False)
class TrustReport:
    """What :func:`assess_fit` adds to :class:`~rumbo.assess.quality.Quality` (its ``trust`` field).

    Attributes
    ----------
    rejected_fraction : float
        Share of the samples the fit set aside (robust fit or Magneto's rule).
    findings : tuple of Finding
        Disturbances and defects, from :func:`rumbo.assess.diagnostics.diagnose`.
    uncertainty : Uncertainty or None
        Covariance of the parameters (None for a calibration judged on a log it was not fitted to).
    inclination_deg : float or None
        Inclination used for the heading error: given, or the median dip measured with the accelerometer.
    inclination_source : str or None
        ``"given"`` or ``"accelerometer"``.
    heading_error_deg : float or None
        The heading error the calibration's uncertainty causes on a level board at
        ``inclination_deg`` (68.3 % bound, :class:`~rumbo.assess.uncertainty.HeadingError`);
        None without an inclination, or when the uncertainty is not trusted.
    heading_error_95_deg : float or None
        Its 95.4 % bound.
    withheld : str or None
        Why the uncertainty's numbers are not given (the data do not determine the model,
        or do not lie on one ellipsoid); None when they are.
    missing_directions : tuple of MissingDirection
        Field directions hardly visited (:func:`rumbo.assess.directions.unvisited`: under
        :data:`~rumbo.assess.directions.VISITED_SHARE` of their coverage cells hold a sample),
        each with which way to turn the board.
    method_choice : MethodChoice or None
        What ``--method auto`` chose and why.
    safer_method : MethodChoice or None
        On poor coverage, the simpler model :func:`~rumbo.fit.select.choose_method` finds
        safer for this data than the one fitted (advice only, found by the pipeline).
    """

    rejected_fraction: float
    findings: tuple[Finding, ...]
    uncertainty: Uncertainty | None
    inclination_deg: float | None
    inclination_source: str | None
    heading_error_deg: float | None
    missing_directions: tuple[MissingDirection, ...]
    method_choice: MethodChoice | None = None
    safer_method: MethodChoice | None = None
    heading_error_95_deg: float | None = None
    withheld: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """What is not a number of :data:`rumbo.assess.reported_numbers.NUMBERS`: the findings and the choices."""
        return {
            "diagnostics": [finding.to_dict() for finding in self.findings],
            "method_choice": self.method_choice.to_dict() if self.method_choice else None,
            "safer_method": self.safer_method.to_dict() if self.safer_method else None,
        }

    def graded_warnings(self, model: str) -> list[tuple[int, str]]:
        """``(grade, message)`` for every problem: 1 marginal, 2 poor."""
        out: list[tuple[int, str]] = [(2 if f.severity == "poor" else 1, f.message) for f in self.findings]
        graded = grade("rejected_fraction", self.rejected_fraction)
        if graded:
            out.append(
                (
                    graded,
                    f"the fit set aside {self.rejected_fraction:.0%} of the samples as disturbed: "
                    "much of the recording was near iron, magnets or wires; record again away from them",
                )
            )
        if self.uncertainty is not None and not self.uncertainty.trusted:
            out.append(
                (
                    2,
                    f"these samples do not determine the {model} fit: its offset is known only to "
                    f"±{self.uncertainty.offset_std_percent:.1f}% of the field, beyond which no error estimate holds "
                    "(none is given); record more orientations, or use a simpler model (--method auto)",
                )
            )
        graded = 0 if self.uncertainty is None else grade("offset_std_percent", self.uncertainty.offset_std_percent)
        if graded and self.uncertainty.trusted:
            out.append(
                (
                    graded,
                    f"the hard-iron offset is determined only to ±{self.uncertainty.offset_std_percent:.1f}% "
                    "of the field: record more samples over more orientations",
                )
            )
        if self.heading_error_deg is not None:
            graded = grade("heading_error_deg", self.heading_error_deg)
            if graded:
                out.append(
                    (
                        graded,
                        f"this calibration alone leaves a heading error up to {self.heading_error_deg:.1f}° (68 %) "
                        f"at inclination {self.inclination_deg:.0f}°: record a fuller, longer sweep",
                    )
                )
        if self.missing_directions and model != "sphere":
            words = "; ".join(missing.words for missing in self.missing_directions)
            advice = "; ".join(f"for {missing.words}, {missing.advice}" for missing in self.missing_directions)
            # Never propose what was done: --method auto chose this model, and the identity fits nothing.
            other = "; or use --method sphere (or --method auto)"
            if self.method_choice is not None or model == "identity":
                other = "" if self.method_choice is not None else "; or use --method auto"
            out.append(
                (
                    1,
                    f"few samples with {words} (under {VISITED_SHARE:.0%} of the coverage cells around it hold one): "
                    f"the {model} fit extrapolates there; {advice}{other}",
                )
            )
        if self.safer_method is not None:
            out.append(_safer_warning(self.safer_method, model))
        return out


def _safer_warning(safer: MethodChoice, model: str) -> tuple[int, str]:
    refit = f"--method {safer.method}" + (" --fix-radius" if safer.known_radius is not None else "")
    article = "an" if safer.label[:1] in "aeiou" else "a"
    return (
        1,
        f"for this data {article} {safer.label} fit is safer than the {model} fit (refit with {refit}): {safer.reason}",
    )


def with_safer_method(quality: Quality, safer: MethodChoice, model: str) -> Quality:
    """``quality`` (of a ``model`` fit, with its trust report) advising the simpler ``safer`` model."""
    level, message = _safer_warning(safer, model)
    return dataclasses.replace(
        quality,
        trust=dataclasses.replace(quality.trust, safer_method=safer),
        warnings=quality.warnings + (message,),
        verdict=VERDICTS[max(VERDICTS.index(quality.verdict), level)],
    )


def _accelerometer(values: Any, n: int) -> np.ndarray:
    """Accelerometer samples as (n, 3) float64; rows with NaN are kept (the checks skip them)."""
    try:
        acc = np.array(values, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise InputError(f"accelerometer must be numbers shaped (N, 3); could not convert: {exc}") from None
    if acc.ndim != 2 or acc.shape[1] != 3:
        raise InputError(f"accelerometer must have shape (N, 3); got shape {acc.shape}")
    if acc.shape[0] != n:
        raise InputError(f"accelerometer has {acc.shape[0]} samples, the magnetometer {n}; they must match")
    return acc


def _measured_inclination(
    calibrated: np.ndarray, acc: np.ndarray | None, keep: np.ndarray
) -> tuple[float | None, str | None]:
    """The median dip of the ``keep`` samples with a usable accelerometer, and its source."""
    if acc is None:
        return None, None
    usable = keep & usable_accelerometer(acc)
    if not usable.any():
        return None, None
    return float(np.median(dip_angles_deg(calibrated[usable], acc[usable]))), "accelerometer"


def _graded(base: Quality, report: TrustReport, model: str) -> Quality:
    """``base`` with the trust report, its warnings and the worst grade of all as the verdict."""
    graded = report.graded_warnings(model)
    worst = max([VERDICTS.index(base.verdict)] + [level for level, _ in graded])
    return dataclasses.replace(
        base,
        verdict=VERDICTS[worst],
        warnings=base.warnings + tuple(message for _, message in graded),
        trust=report,
    )


def assess_fit(
    calibrator: Any,
    samples: Any,
    *,
    accelerometer: Any = None,
    time: Any = None,
    inclination_deg: float | None = None,
    uncertainty: str = "jacobian",
    method_choice: MethodChoice | None = None,
    safer_method: MethodChoice | None = None,
    repeated_share: float | None = None,
    every_sample: Any = None,
    every_time: Any = None,
) -> Quality:
    """The quality of a fitted ``calibrator`` on its raw ``samples`` (N×3), with trust findings.

    Parameters
    ----------
    calibrator : SphereCalibrator or EllipsoidCalibrator
        Fitted on ``samples``.
    samples : array_like, shape (N, 3)
        The raw samples it was fitted on, in time order.
    accelerometer : array_like, shape (N, 3), optional
        Simultaneous accelerometer samples: enables the dip-angle check, poses in the
        coverage guidance and, without ``inclination_deg``, the measured inclination.
    time : array_like, shape (N,), optional
        Sample times in seconds (for the sample-rate check and segment times).
    inclination_deg : float, optional
        The site's inclination (from the World Magnetic Model) for the heading error.
    uncertainty : {"jacobian", "bootstrap"}
        How the parameter covariance is computed.
    method_choice : MethodChoice, optional
        Recorded in the report when ``--method auto`` chose the model.
    safer_method : MethodChoice, optional
        A simpler model found safer for this data (see :func:`needs_advice`), recorded as advice.
    repeated_share : float, optional
        When ``samples`` thin a longer log: the share of all its rows repeating the previous one.
    every_sample, every_time : array_like, shape (M, 3) and (M,), optional
        When ``samples`` thin a longer log (fitted from its moments): all its raw samples
        (and their times), which the coverage, the missing directions and the sample-rate
        check count.

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> from rumbo.fit import EllipsoidCalibrator
    >>> rec = simulate_recording(Magnetometer(hard_iron=[30.0, 0.0, 0.0], noise=0.1), n=2000, attitude="tumble", seed=0)
    >>> fit = EllipsoidCalibrator().fit(rec.magnetometer)
    >>> quality = assess_fit(fit, rec.magnetometer, time=rec.time, inclination_deg=-40.0)
    >>> quality.verdict, quality.trust.findings
    ('good', ())
    >>> bool(quality.trust.heading_error_deg < 0.2)
    True
    """
    if uncertainty not in UNCERTAINTY_METHODS:
        raise InputError(f"uncertainty must be one of {', '.join(UNCERTAINTY_METHODS)}; got {uncertainty!r}")
    x = as_vectors(samples, "samples")
    calibration = calibrator._check_fitted()
    inliers = getattr(calibrator, "inlier_mask_", np.ones(x.shape[0], dtype=bool))
    used = x[inliers]
    base = assess(
        calibration,
        used,
        condition_number=getattr(calibrator, "condition_number_", None),
        coverage_of=every_sample,
        fitted=model_of(calibrator).name,
        chosen=method_choice is not None,
    )
    acc = None if accelerometer is None else _accelerometer(accelerometer, x.shape[0])
    calibrated = calibration.apply(x) / calibration.field_strength
    located = _located_against(calibrator, model_of(calibrator), x, calibrated, base)
    model = model_of(calibrator).name
    every_row = None
    if every_sample is not None:
        every_row = (
            calibration.apply(as_vectors(every_sample, "every_sample")) / calibration.field_strength,
            every_time,
        )
    findings = diagnose(located, x, accelerometer=acc, time=time, repeated_share=repeated_share, every_row=every_row)
    if uncertainty == "bootstrap":
        spread = bootstrap_covariance(x, calibrator)
    else:
        fixed = getattr(calibrator, "known_radius", None) is not None
        spread = fit_uncertainty(calibrator, used, model=model, fixed_radius=fixed)
    if inclination_deg is not None:
        source = "given"
    else:
        inclination_deg, source = _measured_inclination(calibrated, acc, inliers)
    withheld = _withheld(spread, base, model)
    heading_error = None
    if inclination_deg is not None and withheld is None:
        heading_error = expected_heading_error(calibration, spread, inclination_deg)
    missing = missing_directions(calibrated[inliers], inclination_deg=inclination_deg, counts=base.coverage_counts)
    report = TrustReport(
        rejected_fraction=float(1.0 - used.shape[0] / x.shape[0]),
        findings=findings,
        uncertainty=spread,
        inclination_deg=inclination_deg,
        inclination_source=source,
        heading_error_deg=None if heading_error is None else heading_error.deg,
        heading_error_95_deg=None if heading_error is None else heading_error.deg_95,
        withheld=withheld,
        missing_directions=missing,
        method_choice=method_choice,
        safer_method=safer_method,
    )
    return dataclasses.replace(_graded(base, report, model), n_samples=int(x.shape[0]))


def _located_against(calibrator: Any, model: Model, x: np.ndarray, calibrated: np.ndarray, base: Quality) -> np.ndarray:
    """The calibrated samples (unit field) in which to look for disturbed segments.

    A plain fit of samples of which some were disturbed spreads the disturbance over every
    sample (the fit bends towards them), and the segment no longer stands out: a magnet
    beside the board for a tenth of a sweep leaves a 5 % scatter everywhere, the segment
    only 1σ above it. When the spread is graded poor and the fit was not robust, the
    disturbances are looked for against a robust (biweight) fit of the same model, which
    sets them aside and shows them whole; where that fit fails, against the fit itself."""
    if getattr(calibrator, "robust", None) or grade("radial_spread_percent", base.radial_spread_percent) < 2:
        return calibrated
    unused = {"refine", "robust", "outlier_rejection", "rejection_sigma", *model.fixed}
    settings = {key: value for key, value in calibrator.get_params().items() if key not in unused}
    try:
        reference = model.calibrator_for(**settings, robust="biweight").fit(x).calibration_
    except RumboError:
        return calibrated
    return reference.apply(x) / reference.field_strength


#: Why the identity has no heading error: its covariance is that of one scale, which moves no
#: heading, so it would print 0.00° for a sensor nobody has shown to be exact.
IDENTITY_WITHHELD = (
    "no calibration was fitted (the identity), so the sensor's own error is not estimated: choosing no "
    "calibration does not make the sensor exact"
)


def _withheld(spread: Uncertainty, base: Quality, model: str | None = None) -> str | None:
    """Why no error estimate should be printed for this fit, or None."""
    if model == "identity":
        return IDENTITY_WITHHELD
    if not spread.trusted:
        return f"these samples do not determine the model (its offset is known only to ±{spread.offset_std_percent:.2g}% of the field)"
    if grade("radial_spread_percent", base.radial_spread_percent) == 2:
        return (
            f"the samples do not lie on one ellipsoid (radial spread {base.radial_spread_percent:.1f}% of the field): "
            "a model that does not fit has no meaningful error estimate"
        )
    return None


def needs_advice(quality: Quality) -> bool:
    """Whether a fit's coverage is poor enough to compare it with simpler models (directions
    never visited, or coverage below the marginal limit)."""
    missing = quality.trust is not None and bool(quality.trust.missing_directions)
    return missing or grade("coverage_fraction", quality.coverage_fraction) > 0


def assess_calibration(
    calibration: Calibration,
    samples: Any,
    *,
    accelerometer: Any = None,
    time: Any = None,
    condition_number: float | None = None,
) -> Quality:
    """The quality of a given ``calibration`` on raw ``samples`` it was not fitted to, with
    the trust findings a log can carry on its own: disturbances and defects
    (:func:`rumbo.assess.diagnostics.diagnose`) and the directions it never visited.

    Use it to check a stored calibration on a new flight: a motor's current or a new
    payload shows as a segment whose field magnitude or dip departs from the rest.

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> from rumbo.fit import EllipsoidCalibrator
    >>> sensor = Magnetometer(hard_iron=[30.0, 0.0, 0.0], noise=0.1)
    >>> cal = EllipsoidCalibrator().fit(simulate_recording(sensor, n=2000, attitude="tumble", seed=0).magnetometer).calibration_
    >>> flight = simulate_recording(sensor, n=2000, attitude="tumble", seed=1)
    >>> raw = flight.magnetometer.copy()
    >>> raw[800:1000] += 0.3 * np.abs(raw).max()  # a stray field for a tenth of the flight
    >>> quality = assess_calibration(cal, raw, time=flight.time)
    >>> [finding.kind for finding in quality.trust.findings], quality.verdict
    (['magnitude'], 'poor')
    """
    x = as_vectors(samples, "samples")
    base = assess(calibration, x, condition_number=condition_number)
    acc = None if accelerometer is None else _accelerometer(accelerometer, x.shape[0])
    calibrated = calibration.apply(x) / calibration.field_strength
    inclination, source = _measured_inclination(calibrated, acc, np.ones(x.shape[0], dtype=bool))
    report = TrustReport(
        rejected_fraction=0.0,
        findings=diagnose(calibrated, x, accelerometer=acc, time=time),
        uncertainty=None,
        inclination_deg=inclination,
        inclination_source=source,
        heading_error_deg=None,
        missing_directions=missing_directions(calibrated, inclination_deg=inclination, counts=base.coverage_counts),
    )
    fitted = model_of_calibration(calibration)
    return _graded(base, report, "ellipsoid" if fitted is None else fitted.name)
