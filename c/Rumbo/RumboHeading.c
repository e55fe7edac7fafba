/**
 * @file RumboHeading.c
 * @brief Tilt-compensated heading, the port of rumbo.orientation.heading.tilt_compensated.
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboHeading.h"
#include <float.h>

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief sin²(RUMBO_HEADING_MINIMUM_FIELD_ANGLE_DEGREES) = sin²(1°).
 */
#define MINIMUM_FIELD_SINE_SQUARED (3.0458649e-4f)

/**
 * @brief sin²(RUMBO_HEADING_MAXIMUM_PITCH_DEGREES) = sin²(85°).
 */
#define MAXIMUM_PITCH_SINE_SQUARED (0.99240388f)

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Heading of the forward (x) axis, degrees clockwise from magnetic north in [0, 360).
 *
 * Down d = -a/|a|, east e = (d × m)/|d × m|, north n = e × d, heading = atan2(e_x, n_x).
 * Normalisation is folded into one square root: with e' = (-a) × m and n' = e' × (-a),
 * heading = atan2(|a| e'_x, n'_x).
 *
 * @param accelerometer Specific force (any unit); a level board at rest reads (0, 0, -g) in NED axes.
 * @param magnetometer Calibrated magnetometer (any scale).
 * @param frame Axis convention of both vectors.
 * @param headingDegrees Heading, written only on success.
 * @return RumboResultOk; RumboResultNullPointer; RumboResultNonFiniteInput (NaN or infinity);
 * RumboResultZeroVector (or too small for float: |a|²|m|² underflows); RumboResultFieldParallelToGravity (field within 1° of gravity);
 * RumboResultHeadingUndefined (pitch beyond ±85°).
 */
RumboResult RumboHeadingTiltCompensated(const RumboVector accelerometer, const RumboVector magnetometer, const RumboFrame frame, float *const headingDegrees) {
    if (headingDegrees == NULL) {
        return RumboResultNullPointer;
    }
    const RumboVector a = RumboVectorToNed(accelerometer, frame);
    const RumboVector m = RumboVectorToNed(magnetometer, frame);
    const float aSquared = RumboVectorDot(a, a);
    const float mSquared = RumboVectorDot(m, m);
    const float product = aSquared * mSquared;
    if (((product > 0.0f) && (product <= FLT_MAX)) == 0) { // slow path: find out what is wrong
        if ((RumboVectorIsFinite(accelerometer) == 0) || (RumboVectorIsFinite(magnetometer) == 0)) {
            return RumboResultNonFiniteInput;
        }
        return (product == 0.0f) ? RumboResultZeroVector : RumboResultNonFiniteInput; // zero (or underflow), or overflow
    }
    const RumboVector up = a; // -d scaled by |a|
    const RumboVector east = RumboVectorCross(m, up); // (-a) × m = m × a
    const float eastSquared = RumboVectorDot(east, east);
    if ((eastSquared > MINIMUM_FIELD_SINE_SQUARED * product) == 0) {
        return RumboResultFieldParallelToGravity;
    }
    if (a.axis.x * a.axis.x > MAXIMUM_PITCH_SINE_SQUARED * aSquared) {
        return RumboResultHeadingUndefined;
    }
    const float northX = up.axis.y * east.axis.z - up.axis.z * east.axis.y; // x of e' × (-a) = a × e'
    float heading = RumboRadiansToDegrees(atan2f(sqrtf(aSquared) * east.axis.x, northX));
    if (heading < 0.0f) { // atan2f gives [-180, 180]: wrap to [0, 360)
        heading += 360.0f;
        if (heading >= 360.0f) {
            heading = 0.0f;
        }
    }
    *headingDegrees = heading + 0.0f; // -0 becomes +0
    return RumboResultOk;
}

/**
 * @brief True heading = magnetic heading + declination (east positive), wrapped to [0, 360).
 * @param magneticHeadingDegrees Magnetic heading.
 * @param declinationDegrees Declination, east positive.
 * @param trueHeadingDegrees True heading, written only on success.
 * @return RumboResultOk, RumboResultNullPointer or RumboResultNonFiniteInput.
 */
RumboResult RumboHeadingTrue(const float magneticHeadingDegrees, const float declinationDegrees, float *const trueHeadingDegrees) {
    if (trueHeadingDegrees == NULL) {
        return RumboResultNullPointer;
    }
    if ((isfinite(magneticHeadingDegrees) == 0) || (isfinite(declinationDegrees) == 0)) {
        return RumboResultNonFiniteInput;
    }
    *trueHeadingDegrees = RumboWrap360(magneticHeadingDegrees + declinationDegrees);
    return RumboResultOk;
}

//------------------------------------------------------------------------------
// End of file
