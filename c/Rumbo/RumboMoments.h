/**
 * @file RumboMoments.h
 * @brief Internal to the library (Rumbo.h does not include it): the 35 moments of the
 * ellipsoid fit, the C twin of Python's rumbo.fit.moments (DesignMoments: the design
 * vector, the change of frame, the centred moments) and rumbo.fit.accumulate (the sums
 * kept in fixed memory, re-framed when the data drift). Used by RumboOnlineCalibrator.c,
 * RumboEllipsoid.c, RumboAls.c and RumboQuadric.c.
 */

#ifndef RUMBO_MOMENTS_H
#define RUMBO_MOMENTS_H

//------------------------------------------------------------------------------
// Includes

#include "RumboOnlineCalibrator.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Terms of the design vector v(y) = [y1², y2², y3², 2y2y3, 2y1y3, 2y1y2, 2y1, 2y2,
 * 2y3, 1] of rumbo.fit.moments: the quadric's coefficients, and the order of the 10×10
 * scatter matrix.
 */
#define RUMBO_MOMENTS_DESIGN_TERMS (10)

/**
 * @brief Frame of the sums: y = (raw - shift) · inverseScale.
 */
typedef struct {
    float shift[3];
    float inverseScale;
} RumboMomentsFrame;

/**
 * @brief The moments of every sample re-centred for the fit (DesignMoments.centred):
 * z = (y - mean) / spread, with the mean and spread of y in the frame.
 */
typedef struct {
    float mean[3];
    float spread;
    float moments[RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS];
} RumboMomentsCentred;

//------------------------------------------------------------------------------
// Variable declarations

extern const unsigned char rumboMomentsExponents[RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS][3];

//------------------------------------------------------------------------------
// Inline functions

/**
 * @brief Index of the moment Σ y1^i y2^j y3^k in the exponents table: the moments of lower
 * degree (0, 1, 4, 10, 20 for degree 0 to 4), then the place within the degree. Inline, and
 * without a table (constant tables sit in RAM on AVR, one per file that inlines it) or a
 * division (a library call on AVR).
 */
static inline int RumboMomentsIndex(const int i, const int j, const int k) {
    const int degree = i + j + k;
    const int lower = (degree < 2) ? degree : ((degree == 2) ? 4 : ((degree == 3) ? 10 : 20));
    return lower + ((degree - i) * (degree - i + 1)) / 2 + (degree - i - j);
}

/**
 * @brief Returns true before the first buffer joins the sums (the frame is not set yet).
 */
static inline int RumboMomentsSumsAreEmpty(const RumboOnlineCalibrator *const calibrator) {
    return (calibrator->blockCount == 0) && (calibrator->total[0] == 0.0f);
}

//------------------------------------------------------------------------------
// Function declarations

void RumboMomentsChangeFrame(const float *const source, const float gain, const float offset[3], float *const destination);

void RumboMomentsFoldBlock(RumboOnlineCalibrator *const calibrator);

void RumboMomentsStartFrame(RumboOnlineCalibrator *const calibrator);

#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
RumboResult RumboMomentsEmptyBuffer(RumboOnlineCalibrator *const calibrator);
#endif

RumboMomentsFrame RumboMomentsSolveFrame(const RumboOnlineCalibrator *const calibrator);

void RumboMomentsGather(const RumboOnlineCalibrator *const calibrator, const RumboMomentsFrame *const frame, float moments[RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS]);

RumboResult RumboMomentsCentre(const float moments[RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS], float covariance[9], RumboMomentsCentred *const centred);

void RumboMomentsScatter(const float moments[RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS], float scatter[RUMBO_MOMENTS_DESIGN_TERMS * RUMBO_MOMENTS_DESIGN_TERMS]);

float RumboMomentsScatterEntry(const float moments[RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS], const int i, const int j);

float RumboMomentsScatterMonomial(const int i, const int j, int exponents[3]);

#endif

//------------------------------------------------------------------------------
// End of file
