/**
 * @file RumboHeading.h
 * @brief Tilt-compensated heading, the port of rumbo.orientation.heading.tilt_compensated.
 */

#ifndef RUMBO_HEADING_H
#define RUMBO_HEADING_H

//------------------------------------------------------------------------------
// Includes

#include "RumboMath.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Smallest accepted angle between the field and gravity, degrees (as Python's
 * DEFAULT_MIN_FIELD_ANGLE_DEG): within it the horizontal field is under 1.7 % of the total.
 */
#define RUMBO_HEADING_MINIMUM_FIELD_ANGLE_DEGREES (1.0f)

/**
 * @brief Largest pitch, degrees, at which the forward axis still has a heading (as
 * Python's MAX_ELEVATION_DEG).
 */
#define RUMBO_HEADING_MAXIMUM_PITCH_DEGREES (85.0f)

//------------------------------------------------------------------------------
// Function declarations

#ifdef __cplusplus
extern "C" {
#endif

RumboResult RumboHeadingTiltCompensated(const RumboVector accelerometer, const RumboVector magnetometer, const RumboFrame frame, float *const headingDegrees);

RumboResult RumboHeadingTrue(const float magneticHeadingDegrees, const float declinationDegrees, float *const trueHeadingDegrees);

#ifdef __cplusplus
}
#endif

#endif

//------------------------------------------------------------------------------
// End of file
