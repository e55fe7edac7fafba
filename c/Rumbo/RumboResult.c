/**
 * @file RumboResult.c
 * @brief Status codes returned by every Rumbo function that can fail.
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboResult.h"

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Returns a one-line description of a result: what is wrong and what to do.
 */
const char *RumboResultToString(const RumboResult result) {
    switch (result) {
        case RumboResultOk:
            return "ok";
        case RumboResultNullPointer:
            return "a pointer argument is NULL";
        case RumboResultNonFiniteInput:
            return "an input is NaN or infinite; check the sensor read-out";
        case RumboResultZeroVector:
            return "the accelerometer or magnetometer vector is zero";
        case RumboResultFieldParallelToGravity:
            return "the field is within 1 degree of gravity: heading undefined (near a magnetic pole or a disturbance)";
        case RumboResultHeadingUndefined:
            return "pitch beyond +/-85 degrees: the forward axis is near vertical and has no heading";
        case RumboResultNotEnoughSamples:
            return "fewer than 10 samples; keep rotating the sensor";
        case RumboResultSamplesOnAPoint:
            return "all samples are the same vector; rotate the sensor while recording";
        case RumboResultSamplesOnALine:
            return "the samples lie along a line: rotate the sensor through many orientations";
        case RumboResultSamplesOnAPlane:
            return "the samples lie in a plane: also tilt the sensor (nose up and down, each side down)";
        case RumboResultNotAnEllipsoid:
            return "no ellipsoid fits the samples; record a fuller sweep away from disturbances";
        case RumboResultInvalidFieldStrength:
            return "the field strength must be a positive finite number";
    }
    return "unknown result";
}

//------------------------------------------------------------------------------
// End of file
