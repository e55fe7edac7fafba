/**
 * @file RumboOnlineCalibrator.h
 * @brief On-board hard- and soft-iron calibration: every sample updates the 35 fourth-order
 * moments of the ellipsoid fit in fixed memory; Solve runs the fit of Python's
 * rumbo.EllipsoidCalibrator (shape "full", matrix "symmetric") on demand: adjusted least
 * squares (the default estimator, rumbo.fit.als), or Li–Griffiths' fit with
 * SolveLiGriffiths (estimator="li-griffiths").
 */

#ifndef RUMBO_ONLINE_CALIBRATOR_H
#define RUMBO_ONLINE_CALIBRATOR_H

//------------------------------------------------------------------------------
// Includes

#include "RumboCalibration.h"
#include "RumboCoverage.h"
#include "RumboMath.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Monomials y1^i y2^j y3^k with i + j + k ≤ 4: every entry of the 10×10 design
 * scatter matrix is one of them.
 */
#define RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS (35)

/**
 * @brief Samples summed in the block accumulator before it is added to the totals:
 * two-level summation keeps float rounding at about √(N / block) ulp instead of N ulp.
 */
#define RUMBO_ONLINE_CALIBRATOR_BLOCK_SIZE (96)

/**
 * @brief 1: AddSample stores the sample in the 12-sample buffer, and every 12th call adds
 * the buffer to the sums in loops that compilers vectorise (SIMD targets at -O2 or -O3).
 * 0: AddSample adds each sample to the sums at once, in straight-line code: cores without
 * SIMD and -Os, where compilers do not vectorise and the buffered loops would cost more
 * (and the state is 132 bytes smaller: no buffer).
 * Define it (-DRUMBO_ONLINE_CALIBRATOR_VECTORISED=0 or 1) to choose; same results either way.
 */
#ifndef RUMBO_ONLINE_CALIBRATOR_VECTORISED
#if (defined(__SSE2__) || defined(__ARM_NEON) || defined(__ARM_NEON__)) && !defined(__OPTIMIZE_SIZE__)
#define RUMBO_ONLINE_CALIBRATOR_VECTORISED (1)
#else
#define RUMBO_ONLINE_CALIBRATOR_VECTORISED (0)
#endif
#endif

/**
 * @brief Samples held in the calibrator before their monomials join the block sums and
 * their directions the coverage, all at once: the update is then loops over the buffered
 * samples that the compiler vectorises. A multiple of 4 that divides
 * RUMBO_ONLINE_CALIBRATOR_BLOCK_SIZE. On the straight-line path
 * (RUMBO_ONLINE_CALIBRATOR_VECTORISED 0) one slot: the first sample, which sets the frame.
 */
#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
#define RUMBO_ONLINE_CALIBRATOR_BUFFER_SIZE (RUMBO_COVERAGE_BATCH_SIZE)
#else
#define RUMBO_ONLINE_CALIBRATOR_BUFFER_SIZE (1)
#endif

/**
 * @brief Length of the block sums: the 35 moments and one unused slot, so that they are
 * a whole number of groups of 4.
 */
#define RUMBO_ONLINE_CALIBRATOR_BLOCK_LENGTH (36)

/**
 * @brief Fewest samples Solve accepts (Python's MIN_SAMPLES).
 */
#define RUMBO_ONLINE_CALIBRATOR_MINIMUM_SAMPLES (10)

/**
 * @brief Calibrator state. Treat as opaque; sizeof is under 512 bytes (340 on the
 * straight-line path, e.g. an AVR).
 *
 * The moments are of y = (raw - shift) · inverseScale, summed in blocks of 96 (block),
 * then in the totals. The last bufferCount raw samples wait in buffer (by axis) until
 * there are 12. The frame (shift, inverseScale) starts at the first sample (set when the
 * first buffer is added) and moves to the running mean and spread whenever the
 * data drift from it, by an exact change of variables of the moments, so the sums stay
 * centred and of order one in float.
 */
typedef struct {
    float total[RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS];
    float block[RUMBO_ONLINE_CALIBRATOR_BLOCK_LENGTH];
    float buffer[3][RUMBO_ONLINE_CALIBRATOR_BUFFER_SIZE];
    float shift[3];
    float inverseScale;
    uint32_t sampleCount;
    uint32_t blockCount;
    uint32_t bufferCount;
    float coverageCentre[3];
    RumboCoverage coverage;
} RumboOnlineCalibrator;

//------------------------------------------------------------------------------
// Function declarations

#ifdef __cplusplus
extern "C" {
#endif

void RumboOnlineCalibratorInitialise(RumboOnlineCalibrator *const calibrator, const RumboVector coverageCentre);

RumboResult RumboOnlineCalibratorAddSample(RumboOnlineCalibrator *const calibrator, const RumboVector magnetometer);

RumboResult RumboOnlineCalibratorSolve(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, RumboCalibration *const calibration);

RumboResult RumboOnlineCalibratorSolveLiGriffiths(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, RumboCalibration *const calibration);

uint32_t RumboOnlineCalibratorSampleCount(const RumboOnlineCalibrator *const calibrator);

float RumboOnlineCalibratorCoverageFraction(const RumboOnlineCalibrator *const calibrator);

#ifdef __cplusplus
}
#endif

#endif

//------------------------------------------------------------------------------
// End of file
