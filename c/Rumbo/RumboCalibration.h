/**
 * @file RumboCalibration.h
 * @brief The calibration model, written once: calibrated = K (raw - b).
 */

#ifndef RUMBO_CALIBRATION_H
#define RUMBO_CALIBRATION_H

//------------------------------------------------------------------------------
// Includes

#include "RumboMath.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Hard iron offset b (raw units) and soft iron matrix K, row-major:
 * calibrated[i] = sum over j of softIronMatrix[i][j] * (raw[j] - hardIronOffset[j]).
 * The same fields as rumbo.model.Calibration.
 */
typedef struct {
    float hardIronOffset[3];
    float softIronMatrix[3][3];
} RumboCalibration;

//------------------------------------------------------------------------------
// Function declarations

#ifdef __cplusplus
extern "C" {
#endif

RumboResult RumboCalibrationApply(const RumboCalibration *const calibration, const RumboVector raw, RumboVector *const calibrated);

#ifdef __cplusplus
}
#endif

#endif

//------------------------------------------------------------------------------
// End of file
