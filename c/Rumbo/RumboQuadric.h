/**
 * @file RumboQuadric.h
 * @brief Internal to the library (Rumbo.h does not include it): the C twin of Python's
 * rumbo.fit.quadric: the refusal of a point, a line or a plane (check_spread), Li and
 * Griffiths' ellipsoid-specific fit (fit_full_moments, the quadric fit of
 * RumboOnlineCalibratorSolveLiGriffiths) and the quadric as an ellipsoid.
 */

#ifndef RUMBO_QUADRIC_H
#define RUMBO_QUADRIC_H

//------------------------------------------------------------------------------
// Includes

#include "RumboMoments.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief The ellipsoid (z - centre)ᵀ shape (z - centre) = 1 in the centred frame.
 */
typedef struct {
    float centre[3];
    float shape[3][3];
} RumboQuadricEllipsoid;

//------------------------------------------------------------------------------
// Function declarations

RumboResult RumboQuadricCheckSpread(const float covariance[9], float *const smallestVariance);

RumboResult RumboQuadricFitLiGriffiths(const float moments[RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS], const float largestNoiseVariance, float quadric[RUMBO_MOMENTS_DESIGN_TERMS]);

RumboResult RumboQuadricToEllipsoid(const float quadric[RUMBO_MOMENTS_DESIGN_TERMS], RumboQuadricEllipsoid *const ellipsoid);

#endif

//------------------------------------------------------------------------------
// End of file
