/**
 * @file RumboResult.h
 * @brief Status codes returned by every Rumbo function that can fail.
 */

#ifndef RUMBO_RESULT_H
#define RUMBO_RESULT_H

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Status of every Rumbo function that can fail. Outputs are written only when the
 * result is RumboResultOk.
 */
typedef enum {
    RumboResultOk = 0,
    RumboResultNullPointer,
    RumboResultNonFiniteInput,
    RumboResultZeroVector,
    RumboResultFieldParallelToGravity,
    RumboResultHeadingUndefined,
    RumboResultNotEnoughSamples,
    RumboResultSamplesOnAPoint,
    RumboResultSamplesOnALine,
    RumboResultSamplesOnAPlane,
    RumboResultNotAnEllipsoid,
    RumboResultInvalidFieldStrength,
} RumboResult;

//------------------------------------------------------------------------------
// Function declarations

#ifdef __cplusplus
extern "C" {
#endif

const char *RumboResultToString(const RumboResult result);

#ifdef __cplusplus
}
#endif

#endif

//------------------------------------------------------------------------------
// End of file
