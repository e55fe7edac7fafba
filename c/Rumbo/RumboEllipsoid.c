/**
 * @file RumboEllipsoid.c
 * @brief Solve's steps from the calibrator's moments to the calibration (see
 * RumboEllipsoid.h).
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboEllipsoid.h"
#include "RumboFlash.h"
#include "RumboLinearAlgebra.h"
#include "RumboQuadric.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Number of moments and of design terms (shorter names for this file).
 */
#define MOMENTS (RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS)
#define DESIGN_TERMS (RUMBO_MOMENTS_DESIGN_TERMS)

//------------------------------------------------------------------------------
// Function declarations

static RUMBO_NOT_INLINED RumboResult Prepare(const RumboOnlineCalibrator *const calibrator, RumboMomentsCentred *const centred, float *const smallestVariance);
static RUMBO_NOT_INLINED RumboResult Finish(const RumboOnlineCalibrator *const calibrator, const RumboMomentsCentred *const centred, const float quadric[DESIGN_TERMS],
                                            const float fieldStrength, RumboCalibration *const calibration);
static RumboResult CalibrationFromEllipsoid(const RumboMomentsFrame *const frame, const RumboMomentsCentred *const centred, const RumboQuadricEllipsoid *const ellipsoid,
                                            const float fieldStrength, RumboCalibration *const calibration);
static int CalibrationIsFinite(const RumboCalibration *const calibration);

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Solve's steps with the quadric fit given: moments of every sample → centred
 * moments (and the refusal of a point, a line or a plane) → the quadric (fit) → centre
 * and shape (refused unless an ellipsoid) → calibration, written only on success.
 * The steps before and after the fit are functions of their own (not inlined), so that
 * their locals are off the stack while the fit runs: the deepest stack is this frame
 * (the centred moments and the quadric) and the fit's.
 */
RumboResult RumboEllipsoidFit(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, const RumboEllipsoidQuadricFit fit, RumboCalibration *const calibration) {
    if ((calibrator == NULL) || (calibration == NULL)) {
        return RumboResultNullPointer;
    }
    if ((fieldStrength > 0.0f) == 0 || isfinite(fieldStrength) == 0) {
        return RumboResultInvalidFieldStrength;
    }
    if (calibrator->sampleCount < RUMBO_ONLINE_CALIBRATOR_MINIMUM_SAMPLES) {
        return RumboResultNotEnoughSamples;
    }
    RumboMomentsCentred centred;
    float smallestVariance;
    RumboResult result = Prepare(calibrator, &centred, &smallestVariance);
    if (result != RumboResultOk) {
        return result;
    }
    // Every step from here on takes any 35 moments, centred: the fit corrects them for the
    // noise (adjusted least squares) or not (Li–Griffiths).
    float quadric[DESIGN_TERMS];
    result = fit(centred.moments, smallestVariance / (centred.spread * centred.spread), quadric);
    if (result != RumboResultOk) {
        return result;
    }
    return Finish(calibrator, &centred, quadric, fieldStrength, calibration);
}

/**
 * @brief The moments of every sample, centred, and the refusal of a point, a line or a
 * plane (with the samples' smallest variance).
 */
static RumboResult Prepare(const RumboOnlineCalibrator *const calibrator, RumboMomentsCentred *const centred, float *const smallestVariance) {
    const RumboMomentsFrame frame = RumboMomentsSolveFrame(calibrator);
    float moments[MOMENTS];
    float covariance[9];
    RumboMomentsGather(calibrator, &frame, moments);
    const RumboResult result = RumboMomentsCentre(moments, covariance, centred);
    if (result != RumboResultOk) {
        return result;
    }
    return RumboQuadricCheckSpread(covariance, smallestVariance);
}

/**
 * @brief The quadric as an ellipsoid (refused unless one), then the calibration, written
 * only on success.
 */
static RumboResult Finish(const RumboOnlineCalibrator *const calibrator, const RumboMomentsCentred *const centred, const float quadric[DESIGN_TERMS],
                          const float fieldStrength, RumboCalibration *const calibration) {
    RumboQuadricEllipsoid ellipsoid;
    RumboResult result = RumboQuadricToEllipsoid(quadric, &ellipsoid);
    if (result != RumboResultOk) {
        return result;
    }
    const RumboMomentsFrame frame = RumboMomentsSolveFrame(calibrator);
    RumboCalibration fitted;
    result = CalibrationFromEllipsoid(&frame, centred, &ellipsoid, fieldStrength, &fitted);
    if (result != RumboResultOk) {
        return result;
    }
    *calibration = fitted;
    return RumboResultOk;
}

/**
 * @brief Maps the ellipsoid of the centred frame onto a sphere of radius fieldStrength in
 * raw units: K = F · shape^(1/2) / rawSpread, b = raw position of the centre (the centred
 * frame is y = (raw - rawMean) / rawSpread).
 * @return RumboResultOk, or RumboResultNotAnEllipsoid (shape not positive definite, or a
 * result that does not fit in float).
 */
static RumboResult CalibrationFromEllipsoid(const RumboMomentsFrame *const frame, const RumboMomentsCentred *const centred, const RumboQuadricEllipsoid *const ellipsoid,
                                            const float fieldStrength, RumboCalibration *const calibration) {
    const float (*const shape)[3] = ellipsoid->shape;
    float matrix[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            matrix[i * 3 + j] = 0.5f * (shape[i][j] + shape[j][i]);
        }
    }
    float eigenvalues[3];
    float eigenvectors[9];
    RumboLinearAlgebraEigenSymmetric(matrix, 3, eigenvalues, eigenvectors);
    for (int i = 0; i < 3; i++) {
        if ((eigenvalues[i] > 0.0f) == 0) {
            return RumboResultNotAnEllipsoid;
        }
        eigenvalues[i] = sqrtf(eigenvalues[i]);
    }
    const float rawSpread = centred->spread / frame->inverseScale;
    for (int i = 0; i < 3; i++) {
        calibration->hardIronOffset[i] = frame->shift[i] + (centred->mean[i] + centred->spread * ellipsoid->centre[i]) / frame->inverseScale;
        for (int j = 0; j < 3; j++) {
            float value = 0.0f;
            for (int k = 0; k < 3; k++) {
                value += eigenvectors[i * 3 + k] * eigenvalues[k] * eigenvectors[j * 3 + k];
            }
            calibration->softIronMatrix[i][j] = fieldStrength * value / rawSpread;
        }
    }
    return CalibrationIsFinite(calibration) ? RumboResultOk : RumboResultNotAnEllipsoid;
}

/**
 * @brief Returns true if every number of the calibration is finite.
 */
static int CalibrationIsFinite(const RumboCalibration *const calibration) {
    for (int i = 0; i < 3; i++) {
        if (isfinite(calibration->hardIronOffset[i]) == 0) {
            return 0;
        }
        for (int j = 0; j < 3; j++) {
            if (isfinite(calibration->softIronMatrix[i][j]) == 0) {
                return 0;
            }
        }
    }
    return 1;
}

//------------------------------------------------------------------------------
// End of file
