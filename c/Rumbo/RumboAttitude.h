/**
 * @file RumboAttitude.h
 * @brief Attitude from gravity and field (TRIAD), the port of
 * rumbo.orientation.attitude.triad.
 */

#ifndef RUMBO_ATTITUDE_H
#define RUMBO_ATTITUDE_H

//------------------------------------------------------------------------------
// Includes

#include "RumboMath.h"

//------------------------------------------------------------------------------
// Function declarations

#ifdef __cplusplus
extern "C" {
#endif

RumboResult RumboAttitudeTriad(const RumboVector accelerometer, const RumboVector magnetometer, const RumboFrame frame, RumboQuaternion *const quaternion);

#ifdef __cplusplus
}
#endif

#endif

//------------------------------------------------------------------------------
// End of file
