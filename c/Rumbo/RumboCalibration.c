/**
 * @file RumboCalibration.c
 * @brief The calibration model, written once: calibrated = K (raw - b).
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboCalibration.h"

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Calibrates one raw sample: calibrated = K (raw - b).
 * @param calibration Calibration (hard iron offset and soft iron matrix).
 * @param raw Raw sample.
 * @param calibrated Calibrated sample, written only on success.
 * @return RumboResultOk, RumboResultNullPointer, or RumboResultNonFiniteInput when the
 * sample or the calibration holds NaN or infinity (the result would not be finite).
 */
RumboResult RumboCalibrationApply(const RumboCalibration *const calibration, const RumboVector raw, RumboVector *const calibrated) {
    if ((calibration == NULL) || (calibrated == NULL)) {
        return RumboResultNullPointer;
    }
    const float dx = raw.axis.x - calibration->hardIronOffset[0];
    const float dy = raw.axis.y - calibration->hardIronOffset[1];
    const float dz = raw.axis.z - calibration->hardIronOffset[2];
    const float (*const k)[3] = calibration->softIronMatrix;
    const RumboVector result = {.axis = {
        .x = k[0][0] * dx + k[0][1] * dy + k[0][2] * dz,
        .y = k[1][0] * dx + k[1][1] * dy + k[1][2] * dz,
        .z = k[2][0] * dx + k[2][1] * dy + k[2][2] * dz,
    }};
    const float sum = result.axis.x + result.axis.y + result.axis.z; // non-finite if any component is
    if ((isfinite(sum) == 0) && (RumboVectorIsFinite(result) == 0)) {
        return RumboResultNonFiniteInput;
    }
    *calibrated = result;
    return RumboResultOk;
}

//------------------------------------------------------------------------------
// End of file
