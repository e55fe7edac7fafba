/**
 * @file calibration.h
 * @brief Placeholder: replace this file with your own calibration, exported by rumbo from
 * a recording of this board (RumboRecord prints one):
 *
 *     rumbo record --port /dev/ttyUSB0 -o board.csv      (turn the board through every direction)
 *     rumbo fit board.csv -o calibration.json
 *     rumbo export calibration.json --format c-header -o calibration.h
 *
 * This one is the identity: no hard iron offset, K = I (raw counts out).
 */

#ifndef RUMBO_CALIBRATION_EXPORTED_H
#define RUMBO_CALIBRATION_EXPORTED_H

//------------------------------------------------------------------------------
// Definitions

#define RUMBO_CALIBRATION_HARD_IRON_OFFSET {0.0f, 0.0f, 0.0f}
#define RUMBO_CALIBRATION_SOFT_IRON_MATRIX {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}}
#define RUMBO_CALIBRATION_FIELD_STRENGTH (1.0f)

#ifndef RUMBO_EXPORT_FUSION_ONLY
#include "RumboCalibration.h"

static const RumboCalibration rumboCalibration = {.hardIronOffset = RUMBO_CALIBRATION_HARD_IRON_OFFSET, .softIronMatrix = RUMBO_CALIBRATION_SOFT_IRON_MATRIX};
#endif

#endif

//------------------------------------------------------------------------------
// End of file
