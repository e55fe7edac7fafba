/**
 * @file RumboMath.h
 * @brief Vector and quaternion types, result codes, frames and small inline helpers
 * shared by every Rumbo module.
 */

#ifndef RUMBO_MATH_H
#define RUMBO_MATH_H

//------------------------------------------------------------------------------
// Includes

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include "RumboResult.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Three-component vector (body FRD unless stated otherwise).
 */
typedef union {
    float array[3];

    struct {
        float x;
        float y;
        float z;
    } axis;
} RumboVector;

/**
 * @brief Quaternion, scalar first (w, x, y, z).
 */
typedef union {
    float array[4];

    struct {
        float w;
        float x;
        float y;
        float z;
    } element;
} RumboQuaternion;

/**
 * @brief Axis convention of the input vectors: the body axes named like the world frame
 * they coincide with when the device is level and facing north. NED: x forward, y right,
 * z down (Rumbo's own convention). ENU: x right, y forward, z up. NWU: x forward, y left,
 * z up.
 */
typedef enum {
    RumboFrameNed = 0,
    RumboFrameEnu,
    RumboFrameNwu,
} RumboFrame;

/**
 * @brief Pi as a float.
 */
#define RUMBO_PI (3.14159265358979323846f)

//------------------------------------------------------------------------------
// Inline functions

/**
 * @brief Returns true if all three components are finite.
 */
static inline int RumboVectorIsFinite(const RumboVector vector) {
    return isfinite(vector.axis.x) && isfinite(vector.axis.y) && isfinite(vector.axis.z);
}

/**
 * @brief Returns the dot product.
 */
static inline float RumboVectorDot(const RumboVector a, const RumboVector b) {
    return a.axis.x * b.axis.x + a.axis.y * b.axis.y + a.axis.z * b.axis.z;
}

/**
 * @brief Returns the cross product a × b.
 */
static inline RumboVector RumboVectorCross(const RumboVector a, const RumboVector b) {
    const RumboVector result = {.axis = {
        .x = a.axis.y * b.axis.z - a.axis.z * b.axis.y,
        .y = a.axis.z * b.axis.x - a.axis.x * b.axis.z,
        .z = a.axis.x * b.axis.y - a.axis.y * b.axis.x,
    }};
    return result;
}

/**
 * @brief Converts degrees to radians.
 */
static inline float RumboDegreesToRadians(const float degrees) {
    return degrees * (RUMBO_PI / 180.0f);
}

/**
 * @brief Converts radians to degrees.
 */
static inline float RumboRadiansToDegrees(const float radians) {
    return radians * (180.0f / RUMBO_PI);
}

/**
 * @brief Wraps an angle in degrees to [0, 360). Returns 0 for 360 after rounding.
 */
static inline float RumboWrap360(const float degrees) {
    float wrapped = fmodf(degrees, 360.0f);
    if (wrapped < 0.0f) {
        wrapped += 360.0f;
    }
    if (wrapped >= 360.0f) {
        wrapped = 0.0f;
    }
    return wrapped;
}

/**
 * @brief Expresses a vector given in the axis convention frame in body FRD (NED naming).
 */
static inline RumboVector RumboVectorToNed(const RumboVector vector, const RumboFrame frame) {
    RumboVector result = vector;
    switch (frame) {
        case RumboFrameEnu:
            result.axis.x = vector.axis.y;
            result.axis.y = vector.axis.x;
            result.axis.z = -vector.axis.z;
            break;
        case RumboFrameNwu:
            result.axis.y = -vector.axis.y;
            result.axis.z = -vector.axis.z;
            break;
        case RumboFrameNed:
        default:
            break;
    }
    return result;
}

#endif

//------------------------------------------------------------------------------
// End of file
