/**
 * @file RumboAttitude.c
 * @brief Attitude from gravity and field (TRIAD), the port of
 * rumbo.orientation.attitude.triad.
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboAttitude.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief sin²(RUMBO_HEADING_MINIMUM_FIELD_ANGLE_DEGREES) = sin²(1°).
 */
#define MINIMUM_FIELD_SINE_SQUARED (3.0458649e-4f)

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Body→NED attitude quaternion (w, x, y, z), w ≥ 0, by TRIAD with gravity primary:
 * the rotation whose matrix has rows north, east, down (world = R body), where
 * d = -a/|a|, e = (d × m)/|d × m|, n = e × d.
 * @param accelerometer Specific force; level at rest reads (0, 0, -g) in NED axes.
 * @param magnetometer Calibrated magnetometer.
 * @param frame Axis convention of both vectors (the quaternion maps body FRD to NED).
 * @param quaternion Attitude, written only on success.
 * @return RumboResultOk; RumboResultNullPointer; RumboResultNonFiniteInput;
 * RumboResultZeroVector; RumboResultFieldParallelToGravity (field within 1° of gravity).
 */
RumboResult RumboAttitudeTriad(const RumboVector accelerometer, const RumboVector magnetometer, const RumboFrame frame, RumboQuaternion *const quaternion) {
    if (quaternion == NULL) {
        return RumboResultNullPointer;
    }
    if ((RumboVectorIsFinite(accelerometer) == 0) || (RumboVectorIsFinite(magnetometer) == 0)) {
        return RumboResultNonFiniteInput;
    }
    const RumboVector a = RumboVectorToNed(accelerometer, frame);
    const RumboVector m = RumboVectorToNed(magnetometer, frame);
    const float aSquared = RumboVectorDot(a, a);
    const float mSquared = RumboVectorDot(m, m);
    if ((aSquared > 0.0f) == 0 || (mSquared > 0.0f) == 0) {
        return RumboResultZeroVector;
    }
    const RumboVector eastRaw = RumboVectorCross(m, a);
    const float eastSquared = RumboVectorDot(eastRaw, eastRaw);
    if ((eastSquared > MINIMUM_FIELD_SINE_SQUARED * aSquared * mSquared) == 0) {
        return RumboResultFieldParallelToGravity;
    }
    const float downScale = -1.0f / sqrtf(aSquared);
    const float eastScale = 1.0f / sqrtf(eastSquared);
    const RumboVector d = {.axis = {.x = a.axis.x * downScale, .y = a.axis.y * downScale, .z = a.axis.z * downScale}};
    const RumboVector e = {.axis = {.x = eastRaw.axis.x * eastScale, .y = eastRaw.axis.y * eastScale, .z = eastRaw.axis.z * eastScale}};
    const RumboVector n = RumboVectorCross(e, d);
    // Rotation matrix rows n, e, d: R[0][j] = n_j, R[1][j] = e_j, R[2][j] = d_j. Shepperd's method.
    const float trace = n.axis.x + e.axis.y + d.axis.z;
    RumboQuaternion q;
    if ((trace >= n.axis.x) && (trace >= e.axis.y) && (trace >= d.axis.z)) {
        const float s = 2.0f * sqrtf(1.0f + trace);
        q.element.w = 0.25f * s;
        q.element.x = (d.axis.y - e.axis.z) / s;
        q.element.y = (n.axis.z - d.axis.x) / s;
        q.element.z = (e.axis.x - n.axis.y) / s;
    } else if ((n.axis.x >= e.axis.y) && (n.axis.x >= d.axis.z)) {
        const float s = 2.0f * sqrtf(1.0f + n.axis.x - e.axis.y - d.axis.z);
        q.element.w = (d.axis.y - e.axis.z) / s;
        q.element.x = 0.25f * s;
        q.element.y = (n.axis.y + e.axis.x) / s;
        q.element.z = (n.axis.z + d.axis.x) / s;
    } else if (e.axis.y >= d.axis.z) {
        const float s = 2.0f * sqrtf(1.0f + e.axis.y - n.axis.x - d.axis.z);
        q.element.w = (n.axis.z - d.axis.x) / s;
        q.element.x = (n.axis.y + e.axis.x) / s;
        q.element.y = 0.25f * s;
        q.element.z = (e.axis.z + d.axis.y) / s;
    } else {
        const float s = 2.0f * sqrtf(1.0f + d.axis.z - n.axis.x - e.axis.y);
        q.element.w = (e.axis.x - n.axis.y) / s;
        q.element.x = (n.axis.z + d.axis.x) / s;
        q.element.y = (e.axis.z + d.axis.y) / s;
        q.element.z = 0.25f * s;
    }
    if (q.element.w < 0.0f) {
        q.element.w = -q.element.w;
        q.element.x = -q.element.x;
        q.element.y = -q.element.y;
        q.element.z = -q.element.z;
    }
    *quaternion = q;
    return RumboResultOk;
}

//------------------------------------------------------------------------------
// End of file
