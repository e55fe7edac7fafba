/**
 * @file RumboAls.h
 * @brief Internal to the library (Rumbo.h does not include it): adjusted least squares,
 * the C twin of Python's rumbo.fit.als (fit_als, shape "full"), the quadric fit of
 * RumboOnlineCalibratorSolve.
 */

#ifndef RUMBO_ALS_H
#define RUMBO_ALS_H

//------------------------------------------------------------------------------
// Includes

#include "RumboMoments.h"

//------------------------------------------------------------------------------
// Function declarations

RumboResult RumboAlsFitQuadric(const float moments[RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS], const float largestNoiseVariance, float quadric[RUMBO_MOMENTS_DESIGN_TERMS]);

#endif

//------------------------------------------------------------------------------
// End of file
