/**
 * @file RumboAttitude.h
 * @brief Attitude from gravity and field (TRIAD), the port of rumbo.attitude.triad.
 */

#ifndef RUMBO_ATTITUDE_H
#define RUMBO_ATTITUDE_H

//------------------------------------------------------------------------------
// Includes

#include "RumboMath.h"

//------------------------------------------------------------------------------
// Function declarations

RumboResult RumboAttitudeTriad(const RumboVector accelerometer, const RumboVector magnetometer, const RumboFrame frame, RumboQuaternion *const quaternion);

#endif

//------------------------------------------------------------------------------
// End of file
