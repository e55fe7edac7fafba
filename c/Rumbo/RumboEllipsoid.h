/**
 * @file RumboEllipsoid.h
 * @brief Internal to the library (Rumbo.h does not include it): the steps of the
 * ellipsoid fit from the calibrator's moments to the calibration, the C twin of Python's
 * rumbo.fit.ellipsoid (EllipsoidCalibrator.fit, shape "full", matrix "symmetric") with the
 * quadric fit (the estimator) as a parameter.
 */

#ifndef RUMBO_ELLIPSOID_H
#define RUMBO_ELLIPSOID_H

//------------------------------------------------------------------------------
// Includes

#include "RumboMoments.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief The step of Solve that fits the quadric to the centred moments: adjusted least
 * squares (RumboAlsFitQuadric) or Li–Griffiths (RumboQuadricFitLiGriffiths).
 * largestNoiseVariance, the smallest variance of the samples in the centred frame, bounds
 * the noise variance.
 */
typedef RumboResult (*RumboEllipsoidQuadricFit)(const float moments[RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS], const float largestNoiseVariance,
                                                float quadric[RUMBO_MOMENTS_DESIGN_TERMS]);

//------------------------------------------------------------------------------
// Function declarations

RumboResult RumboEllipsoidFit(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, const RumboEllipsoidQuadricFit fit, RumboCalibration *const calibration);

#endif

//------------------------------------------------------------------------------
// End of file
