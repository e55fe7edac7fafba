/**
 * @file RumboOnlineCalibrator.c
 * @brief On-board hard- and soft-iron calibration: every sample updates the 35 fourth-order
 * moments of the ellipsoid fit in fixed memory; Solve runs the fit of Python's
 * rumbo.EllipsoidCalibrator (shape "full", matrix "symmetric") on demand: adjusted least
 * squares (the default estimator, rumbo.fit.als), or Li–Griffiths' fit with
 * SolveLiGriffiths (estimator="li-griffiths").
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboAls.h"
#include "RumboEllipsoid.h"
#include "RumboMoments.h"
#include "RumboOnlineCalibrator.h"
#include "RumboQuadric.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Number of moments, buffered samples and block sums length (shorter names for
 * this file).
 */
#define MOMENTS (RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS)
#define BUFFER (RUMBO_ONLINE_CALIBRATOR_BUFFER_SIZE)
#define BLOCK_LENGTH (RUMBO_ONLINE_CALIBRATOR_BLOCK_LENGTH)

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Initialises the calibrator: no samples, no coverage.
 * @param calibrator Calibrator.
 * @param coverageCentre Raw vector about which directions are binned for the coverage
 * statistics: the hard iron offset of the calibration in use (zeros if there is none).
 */
void RumboOnlineCalibratorInitialise(RumboOnlineCalibrator *const calibrator, const RumboVector coverageCentre) {
    for (int index = 0; index < MOMENTS; index++) {
        calibrator->total[index] = 0.0f;
    }
    for (int index = 0; index < BLOCK_LENGTH; index++) {
        calibrator->block[index] = 0.0f;
    }
    for (int axis = 0; axis < 3; axis++) {
        for (int sample = 0; sample < BUFFER; sample++) {
            calibrator->buffer[axis][sample] = 0.0f;
        }
        calibrator->shift[axis] = 0.0f;
        calibrator->coverageCentre[axis] = coverageCentre.array[axis];
    }
    calibrator->inverseScale = 1.0f;
    calibrator->sampleCount = 0;
    calibrator->blockCount = 0;
    calibrator->bufferCount = 0;
    RumboCoverageInitialise(&calibrator->coverage);
}

/**
 * @brief Adds one raw magnetometer sample to the moments and the coverage.
 * @param calibrator Calibrator.
 * @param magnetometer Raw sample (any unit).
 * @return RumboResultOk, or RumboResultNonFiniteInput (the sample is ignored).
 */
RumboResult RumboOnlineCalibratorAddSample(RumboOnlineCalibrator *const calibrator, const RumboVector magnetometer) {
    const float x = magnetometer.axis.x;
    const float y = magnetometer.axis.y;
    const float z = magnetometer.axis.z;
#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
    // Written before the check: a refused sample's slot is not counted and is overwritten.
    const uint32_t slot = calibrator->bufferCount;
    calibrator->buffer[0][slot] = x;
    calibrator->buffer[1][slot] = y;
    calibrator->buffer[2][slot] = z;
    if (((x - x) + (y - y) + (z - z)) != 0.0f) { // NaN unless all three are finite
        return RumboResultNonFiniteInput;
    }
    calibrator->sampleCount++;
    calibrator->bufferCount = slot + 1;
    if (slot == (BUFFER - 1)) {
        return RumboMomentsEmptyBuffer(calibrator);
    }
    return RumboResultOk;
#else
    if (((x - x) + (y - y) + (z - z)) != 0.0f) { // NaN unless all three are finite
        return RumboResultNonFiniteInput;
    }
    if (RumboMomentsSumsAreEmpty(calibrator) && (calibrator->sampleCount == 0)) {
        calibrator->buffer[0][0] = x;
        calibrator->buffer[1][0] = y;
        calibrator->buffer[2][0] = z;
        RumboMomentsStartFrame(calibrator);
    }
    const float s = calibrator->inverseScale;
    const float x1 = (x - calibrator->shift[0]) * s;
    const float x2 = (y - calibrator->shift[1]) * s;
    const float x3 = (z - calibrator->shift[2]) * s;
    const float xx = x1 * x1, xy = x1 * x2, xz = x1 * x3, yy = x2 * x2, yz = x2 * x3, zz = x3 * x3;
    float *const b = calibrator->block; // the moments in the order of the exponents table
    b[1] += x1; b[2] += x2; b[3] += x3;
    b[4] += xx; b[5] += xy; b[6] += xz; b[7] += yy; b[8] += yz; b[9] += zz;
    b[10] += xx * x1; b[11] += xx * x2; b[12] += xx * x3; b[13] += xy * x2; b[14] += xy * x3;
    b[15] += xz * x3; b[16] += yy * x2; b[17] += yy * x3; b[18] += yz * x3; b[19] += zz * x3;
    b[20] += xx * xx; b[21] += xx * xy; b[22] += xx * xz; b[23] += xx * yy; b[24] += xx * yz;
    b[25] += xx * zz; b[26] += xy * yy; b[27] += xy * yz; b[28] += xy * zz; b[29] += xz * zz;
    b[30] += yy * yy; b[31] += yy * yz; b[32] += yy * zz; b[33] += yz * zz; b[34] += zz * zz;
    const RumboVector direction = {.axis = {.x = x - calibrator->coverageCentre[0], .y = y - calibrator->coverageCentre[1], .z = z - calibrator->coverageCentre[2]}};
    RumboCoverageAdd(&calibrator->coverage, direction);
    calibrator->sampleCount++;
    if (++calibrator->blockCount == RUMBO_ONLINE_CALIBRATOR_BLOCK_SIZE) {
        RumboMomentsFoldBlock(calibrator);
    }
    return RumboResultOk;
#endif
}

/**
 * @brief Fits the ellipsoid to every sample added so far and maps it onto a sphere of
 * radius fieldStrength: the calibration Python's
 * EllipsoidCalibrator(field_strength=fieldStrength).fit(samples) returns (adjusted least
 * squares, symmetric K).
 *
 * Adjusted least squares removes the bias the noise gives every algebraic fit (percents
 * of the field when the samples cover a band, as on a vehicle that tilts ±30°): it
 * estimates the noise variance from the same moments (a fixed number of 10×10
 * eigenproblems) and does not force an ellipsoid, so samples that determine none give
 * RumboResultNotAnEllipsoid.
 *
 * @param calibrator Calibrator (not modified: Solve may be called any number of times).
 * @param fieldStrength Radius of the calibrated sphere (1 for unit output, or the local
 * field strength in the output unit).
 * @param calibration Result, written only on success.
 * @return RumboResultOk; RumboResultNullPointer; RumboResultInvalidFieldStrength;
 * RumboResultNotEnoughSamples (fewer than 10); RumboResultSamplesOnAPoint, ...OnALine,
 * ...OnAPlane (rotate the sensor through more orientations); RumboResultNotAnEllipsoid
 * (no ellipsoid fits: a disturbance, or too narrow a band of directions for the noise).
 */
RumboResult RumboOnlineCalibratorSolve(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, RumboCalibration *const calibration) {
    return RumboEllipsoidFit(calibrator, fieldStrength, RumboAlsFitQuadric, calibration);
}

/**
 * @brief Solve with Li–Griffiths' ellipsoid-specific fit instead: Python's
 * EllipsoidCalibrator(estimator="li-griffiths", field_strength=fieldStrength). Biased by
 * the noise (see Solve), but an ellipsoid whenever the samples span three dimensions.
 * Linked only if called. Same parameters and results as Solve.
 */
RumboResult RumboOnlineCalibratorSolveLiGriffiths(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, RumboCalibration *const calibration) {
    return RumboEllipsoidFit(calibrator, fieldStrength, RumboQuadricFitLiGriffiths, calibration);
}

/**
 * @brief Returns the number of samples added.
 */
uint32_t RumboOnlineCalibratorSampleCount(const RumboOnlineCalibrator *const calibrator) {
    return calibrator->sampleCount;
}

/**
 * @brief Returns the fraction of the 100 equal-area cells of directions (about the
 * coverage centre) that hold a sample; Python's quality thresholds: above 0.65 good.
 */
float RumboOnlineCalibratorCoverageFraction(const RumboOnlineCalibrator *const calibrator) {
#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
    RumboCoverage coverage = calibrator->coverage; // with the samples still in the buffer
    RumboCoverageAddBatch(&coverage, calibrator->buffer[0], calibrator->buffer[1], calibrator->buffer[2], calibrator->coverageCentre,
                          (int) calibrator->bufferCount);
    return RumboCoverageFraction(&coverage);
#else
    return RumboCoverageFraction(&calibrator->coverage); // each sample is added at once: no buffer
#endif
}

//------------------------------------------------------------------------------
// End of file
