/**
 * @file RumboOnlineCalibrator.c
 * @brief On-board hard- and soft-iron calibration: every sample updates the 35 fourth-order
 * moments of the ellipsoid fit in fixed memory; Solve runs the fit of Python's
 * rumbo.EllipsoidCalibrator (shape "full", matrix "symmetric") on demand: adjusted least
 * squares (the default estimator, rumbo.fit.als), or Li–Griffiths' fit with
 * SolveLiGriffiths (estimator="li-griffiths").
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboLinearAlgebra.h"
#include "RumboOnlineCalibrator.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Number of moments (shorter name for this file).
 */
#define MOMENTS (RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS)

/**
 * @brief Buffered samples, block sums length (shorter names for this file), and the
 * lanes of the partial sums of a buffer (4: one SSE or NEON register of floats).
 */
#define BUFFER (RUMBO_ONLINE_CALIBRATOR_BUFFER_SIZE)
#define BLOCK_LENGTH (RUMBO_ONLINE_CALIBRATOR_BLOCK_LENGTH)
#define LANES (4)

/**
 * @brief 1: AddSample stores the sample in the 12-sample buffer, and every 12th call adds
 * the buffer to the sums in loops that compilers vectorise (SIMD targets at -O2 or -O3).
 * 0: AddSample adds each sample to the sums at once, in straight-line code: cores without
 * SIMD and -Os, where compilers do not vectorise and the buffered loops would cost more.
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
 * @brief Keeps the once-per-buffer work out of AddSample's every-sample path (an inlined
 * copy would make every call save registers for it). Only a hint: empty for compilers
 * other than GCC and Clang.
 */
#if defined(__GNUC__)
#define NOT_INLINED __attribute__((noinline))
#else
#define NOT_INLINED
#endif

/**
 * @brief Compile-time checks: the buffer is whole groups of lanes and divides the block,
 * and the block sums hold the moments in whole groups of lanes.
 */
typedef char BufferIsWholeLanes[((BUFFER % LANES) == 0) ? 1 : -1];
typedef char BufferDividesBlock[((RUMBO_ONLINE_CALIBRATOR_BLOCK_SIZE % BUFFER) == 0) ? 1 : -1];
typedef char BlockLengthIsWholeLanes[((BLOCK_LENGTH % LANES) == 0) && (BLOCK_LENGTH >= MOMENTS) ? 1 : -1];

/**
 * @brief The frame moves when the mean is more than 1/8 of the spread from the shift
 * (squared: 1/64) or the spread leaves [1/2, 2] of the scale (squared: [1/4, 4]).
 */
#define MAXIMUM_MEAN_OFFSET_SQUARED (1.0f / 64.0f)
#define MINIMUM_SPREAD_SQUARED (0.25f)
#define MAXIMUM_SPREAD_SQUARED (4.0f)

/**
 * @brief Smallest ratio of the samples' smallest to largest variance (Python's
 * _FLATNESS_LIMIT): below it they lie on a line or in a plane.
 */
#define FLATNESS_LIMIT (1e-3f)

/**
 * @brief Fixed-point iterations of the noise variance in the adjusted least squares fit
 * (s ← 1 / μ_max(L⁻¹ (N1 − s N2) L⁻ᵀ) from s = 0). Each one multiplies the distance to the
 * root by about s, the noise variance over the squared spread of the samples (below 1e-2
 * for noise up to 3 % of the field, even on a ±10° band), so 3 leave s within 2e-4 of the
 * root (1e-5 on a ±30° band) and the fit within float rounding of the converged one
 * (benchmarks/c_accuracy.py: within 0.009 offset standard errors of Python's float64
 * ALS). A fixed number: Solve always takes the same time.
 */
#define NOISE_ITERATIONS (3)

/**
 * @brief Exponents (i, j, k) of each moment Σ y1^i y2^j y3^k: by degree, then i and j descending.
 */
static const unsigned char exponents[MOMENTS][3] = {
    {0, 0, 0},
    {1, 0, 0}, {0, 1, 0}, {0, 0, 1},
    {2, 0, 0}, {1, 1, 0}, {1, 0, 1}, {0, 2, 0}, {0, 1, 1}, {0, 0, 2},
    {3, 0, 0}, {2, 1, 0}, {2, 0, 1}, {1, 2, 0}, {1, 1, 1}, {1, 0, 2}, {0, 3, 0}, {0, 2, 1}, {0, 1, 2}, {0, 0, 3},
    {4, 0, 0}, {3, 1, 0}, {3, 0, 1}, {2, 2, 0}, {2, 1, 1}, {2, 0, 2}, {1, 3, 0}, {1, 2, 1}, {1, 1, 2}, {1, 0, 3},
    {0, 4, 0}, {0, 3, 1}, {0, 2, 2}, {0, 1, 3}, {0, 0, 4},
};

/**
 * @brief Binomial coefficients C(n, k) for n ≤ 4.
 */
static const float binomial[5][5] = {
    {1.0f, 0.0f, 0.0f, 0.0f, 0.0f},
    {1.0f, 1.0f, 0.0f, 0.0f, 0.0f},
    {1.0f, 2.0f, 1.0f, 0.0f, 0.0f},
    {1.0f, 3.0f, 3.0f, 1.0f, 0.0f},
    {1.0f, 4.0f, 6.0f, 4.0f, 1.0f},
};

/**
 * @brief The design vector v(y) = [y1², y2², y3², 2y2y3, 2y1y3, 2y1y2, 2y1, 2y2, 2y3, 1]
 * of rumbo.fit.moments: exponents and coefficient of each term.
 */
#define DESIGN_TERMS (10)
static const unsigned char designExponents[DESIGN_TERMS][3] = {
    {2, 0, 0}, {0, 2, 0}, {0, 0, 2}, {0, 1, 1}, {1, 0, 1}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0},
};
static const float designCoefficients[DESIGN_TERMS] = {1.0f, 1.0f, 1.0f, 2.0f, 2.0f, 2.0f, 2.0f, 2.0f, 2.0f, 1.0f};

/**
 * @brief hermite[k][j]: the coefficient of y^j in the Hermite polynomial He_k(y; s), whose
 * expectation over y = y₀ + e, e ~ N(0, s), is y₀^k; that term carries s^((k − j) / 2):
 * He₂ = y² − s, He₃ = y³ − 3 s y, He₄ = y⁴ − 6 s y² + 3 s² (rumbo.fit.als).
 */
static const float hermite[5][5] = {
    {1.0f, 0.0f, 0.0f, 0.0f, 0.0f},
    {0.0f, 1.0f, 0.0f, 0.0f, 0.0f},
    {-1.0f, 0.0f, 1.0f, 0.0f, 0.0f},
    {0.0f, -3.0f, 0.0f, 1.0f, 0.0f},
    {3.0f, 0.0f, -6.0f, 0.0f, 1.0f},
};

/**
 * @brief Frame of the sums: y = (raw - shift) · inverseScale.
 */
typedef struct {
    float shift[3];
    float inverseScale;
} Frame;

/**
 * @brief The moments of every sample re-centred for the fit (DesignMoments.centred):
 * z = (y - mean) / spread, with the mean, covariance and spread of y in the frame.
 */
typedef struct {
    float mean[3];
    float covariance[9];
    float spread;
    float moments[MOMENTS];
} CentredMoments;

/**
 * @brief The fit reduced to its quadratic terms: M = S11 - S12 S22⁻¹ S21 (6×6, row-major)
 * and its trace, and X = S22⁻¹ S21 (by column of S21), which gives the linear terms and
 * the constant from the quadratic ones.
 */
typedef struct {
    float matrix[36];
    float linear[6][4];
    float trace;
} ReducedScatter;

/**
 * @brief The ellipsoid (z - centre)ᵀ shape (z - centre) = 1 in the centred frame.
 */
typedef struct {
    float centre[3];
    float shape[3][3];
} Ellipsoid;

/**
 * @brief The step of Solve that fits the quadric to the centred moments: adjusted least
 * squares or Li–Griffiths. largestNoiseVariance, the smallest variance of the samples in
 * the centred frame, bounds the noise variance.
 */
typedef RumboResult (*QuadricFit)(const float moments[MOMENTS], const float largestNoiseVariance, float quadric[DESIGN_TERMS]);

//------------------------------------------------------------------------------
// Function declarations

static int MonomialIndex(const int i, const int j, const int k);
static void ChangeFrame(const float *const source, const float gain, const float offset[3], float *const destination);
static void FoldBlock(RumboOnlineCalibrator *const calibrator);
static inline void FoldLanes(float partial[LANES], const float a[BUFFER]);
static inline void FoldLanesProduct(float partial[LANES], const float a[BUFFER], const float b[BUFFER]);
static void AddBuffer(float block[BLOCK_LENGTH], const float raw1[BUFFER], const float raw2[BUFFER], const float raw3[BUFFER], const float shift[3], const float inverseScale);
static void StartFrame(RumboOnlineCalibrator *const calibrator);
static int SumsAreEmpty(const RumboOnlineCalibrator *const calibrator);
#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
NOT_INLINED static RumboResult EmptyBuffer(RumboOnlineCalibrator *const calibrator);
#endif
static Frame FirstSampleFrame(const RumboOnlineCalibrator *const calibrator);
static Frame SolveFrame(const RumboOnlineCalibrator *const calibrator);
static void GatherMoments(const RumboOnlineCalibrator *const calibrator, const Frame *const frame, float moments[MOMENTS]);
static RumboResult CentreMoments(const float moments[MOMENTS], CentredMoments *const centred);
static RumboResult CheckSpread(const float covariance[9], float *const smallestVariance);
static void ScatterMatrix(const float moments[MOMENTS], float scatter[DESIGN_TERMS * DESIGN_TERMS]);
static void CorrectionTerms(const float moments[MOMENTS], float first[MOMENTS], float second[MOMENTS]);
static void Congruence(const float lower[DESIGN_TERMS * DESIGN_TERMS], float matrix[DESIGN_TERMS * DESIGN_TERMS]);
static float LargestEigenpair(float matrix[DESIGN_TERMS * DESIGN_TERMS], float vector[DESIGN_TERMS]);
static RumboResult NullVector(const float moments[MOMENTS], float quadric[DESIGN_TERMS]);
static RumboResult FitQuadricAdjusted(const float moments[MOMENTS], const float largestNoiseVariance, float quadric[DESIGN_TERMS]);
static int ReduceScatter(const float moments[MOMENTS], ReducedScatter *const reduced);
static void ConstraintMatrix(float constraint[36]);
static int FactorShifted(const ReducedScatter *const reduced, const float constraint[36], float lower[36]);
static int LargestEigenvector(const float lower[36], const float constraint[36], float quadratic[6]);
static RumboResult FitQuadricLiGriffiths(const float moments[MOMENTS], const float largestNoiseVariance, float quadric[DESIGN_TERMS]);
static RumboResult QuadricToEllipsoid(const float quadric[DESIGN_TERMS], Ellipsoid *const ellipsoid);
static RumboResult CalibrationFromEllipsoid(const Frame *const frame, const CentredMoments *const centred, const Ellipsoid *const ellipsoid,
                                            const float fieldStrength, RumboCalibration *const calibration);
static int CalibrationIsFinite(const RumboCalibration *const calibration);
static RumboResult SolveWith(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, const QuadricFit fit, RumboCalibration *const calibration);

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Initialises the calibrator: no samples, no coverage.
 * @param calibrator Calibrator.
 * @param coverageCentre Raw vector about which directions are binned for the coverage
 * statistics: the hard iron offset of the calibration in use (zeros if there is none).
 */
void RumboOnlineCalibratorInitialise(RumboOnlineCalibrator *const calibrator, const RumboVector coverageCentre) {
    for (int index = 0; index < MOMENTS; index++) {
        calibrator->total[index] = 0.0f;
    }
    for (int index = 0; index < BLOCK_LENGTH; index++) {
        calibrator->block[index] = 0.0f;
    }
    for (int axis = 0; axis < 3; axis++) {
        for (int sample = 0; sample < BUFFER; sample++) {
            calibrator->buffer[axis][sample] = 0.0f;
        }
        calibrator->shift[axis] = 0.0f;
        calibrator->coverageCentre[axis] = coverageCentre.array[axis];
    }
    calibrator->inverseScale = 1.0f;
    calibrator->sampleCount = 0;
    calibrator->blockCount = 0;
    calibrator->bufferCount = 0;
    RumboCoverageInitialise(&calibrator->coverage);
}

/**
 * @brief Index of the moment Σ y1^i y2^j y3^k in the exponents table.
 */
static int MonomialIndex(const int i, const int j, const int k) {
    static const int degreeStart[5] = {0, 1, 4, 10, 20};
    const int degree = i + j + k;
    return degreeStart[degree] + ((degree - i) * (degree - i + 1)) / 2 + (degree - i - j);
}

/**
 * @brief The moments of y' = gain · y + offset from those of y (exact change of
 * variables by the binomial expansion).
 */
static void ChangeFrame(const float *const source, const float gain, const float offset[3], float *const destination) {
    float gainPower[5];
    float offsetPower[3][5];
    gainPower[0] = 1.0f;
    for (int axis = 0; axis < 3; axis++) {
        offsetPower[axis][0] = 1.0f;
    }
    for (int power = 1; power < 5; power++) {
        gainPower[power] = gainPower[power - 1] * gain;
        for (int axis = 0; axis < 3; axis++) {
            offsetPower[axis][power] = offsetPower[axis][power - 1] * offset[axis];
        }
    }
    for (int index = 0; index < MOMENTS; index++) {
        const int p = exponents[index][0];
        const int q = exponents[index][1];
        const int r = exponents[index][2];
        float sum = 0.0f;
        for (int i = 0; i <= p; i++) {
            for (int j = 0; j <= q; j++) {
                for (int k = 0; k <= r; k++) {
                    const float weight = binomial[p][i] * binomial[q][j] * binomial[r][k] * gainPower[i + j + k] *
                                         offsetPower[0][p - i] * offsetPower[1][q - j] * offsetPower[2][r - k];
                    sum += weight * source[MonomialIndex(i, j, k)];
                }
            }
        }
        destination[index] = sum;
    }
}

/**
 * @brief Adds the block sums to the totals and moves the frame to the data if they drifted.
 */
static void FoldBlock(RumboOnlineCalibrator *const calibrator) {
    calibrator->block[0] = (float) calibrator->blockCount;
    for (int index = 0; index < MOMENTS; index++) {
        calibrator->total[index] += calibrator->block[index];
        calibrator->block[index] = 0.0f;
    }
    calibrator->blockCount = 0;
    const float count = calibrator->total[0];
    const float mean[3] = {calibrator->total[1] / count, calibrator->total[2] / count, calibrator->total[3] / count};
    const float meanSquared = mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2];
    const float spreadSquared = (calibrator->total[4] + calibrator->total[7] + calibrator->total[9]) / count - meanSquared;
    const int spreadOff = (spreadSquared > 0.0f) && ((spreadSquared < MINIMUM_SPREAD_SQUARED) || (spreadSquared > MAXIMUM_SPREAD_SQUARED));
    if ((meanSquared <= MAXIMUM_MEAN_OFFSET_SQUARED) && (spreadOff == 0)) {
        return;
    }
    const float gain = (spreadSquared > 0.0f) ? 1.0f / sqrtf(spreadSquared) : 1.0f;
    const float newInverseScale = calibrator->inverseScale * gain;
    float offset[3];
    for (int axis = 0; axis < 3; axis++) {
        const float newShift = calibrator->shift[axis] + mean[axis] / calibrator->inverseScale;
        offset[axis] = (calibrator->shift[axis] - newShift) * newInverseScale;
        calibrator->shift[axis] = newShift;
    }
    float moved[MOMENTS];
    ChangeFrame(calibrator->total, newInverseScale / calibrator->inverseScale, offset, moved);
    for (int index = 0; index < MOMENTS; index++) {
        calibrator->total[index] = moved[index];
    }
    calibrator->inverseScale = newInverseScale;
}

/**
 * @brief partial[lane] = Σ_j a[lane + 4j]: the buffer's values folded onto 4 lanes.
 */
static inline void FoldLanes(float partial[LANES], const float a[BUFFER]) {
    for (int lane = 0; lane < LANES; lane++) {
        float sum = a[lane];
        for (int group = 1; group < (BUFFER / LANES); group++) {
            sum += a[group * LANES + lane];
        }
        partial[lane] = sum;
    }
}

/**
 * @brief partial[lane] = Σ_j a[lane + 4j] · b[lane + 4j].
 */
static inline void FoldLanesProduct(float partial[LANES], const float a[BUFFER], const float b[BUFFER]) {
    for (int lane = 0; lane < LANES; lane++) {
        float sum = a[lane] * b[lane];
        for (int group = 1; group < (BUFFER / LANES); group++) {
            sum += a[group * LANES + lane] * b[group * LANES + lane];
        }
        partial[lane] = sum;
    }
}

/**
 * @brief Adds the 34 monomials of the buffered raw samples, normalised in the frame
 * (shift, inverseScale), to the block sums (block[0], the count, is left alone). Every
 * step is a loop over the buffered samples (or over 4 lanes of partial sums), which
 * compilers vectorise: each moment is summed on 4 lanes of 3 samples, the lanes pairwise.
 */
static void AddBuffer(float block[BLOCK_LENGTH], const float raw1[BUFFER], const float raw2[BUFFER], const float raw3[BUFFER], const float shift[3], const float inverseScale) {
    float x1[BUFFER], x2[BUFFER], x3[BUFFER];
    for (int sample = 0; sample < BUFFER; sample++) {
        x1[sample] = (raw1[sample] - shift[0]) * inverseScale;
        x2[sample] = (raw2[sample] - shift[1]) * inverseScale;
        x3[sample] = (raw3[sample] - shift[2]) * inverseScale;
    }
    float xx[BUFFER], xy[BUFFER], xz[BUFFER], yy[BUFFER], yz[BUFFER], zz[BUFFER];
    for (int sample = 0; sample < BUFFER; sample++) {
        xx[sample] = x1[sample] * x1[sample];
        xy[sample] = x1[sample] * x2[sample];
        xz[sample] = x1[sample] * x3[sample];
        yy[sample] = x2[sample] * x2[sample];
        yz[sample] = x2[sample] * x3[sample];
        zz[sample] = x3[sample] * x3[sample];
    }
    float partial[BLOCK_LENGTH][LANES]; // partial[k]: moment k (the exponents table) on 4 lanes
    for (int lane = 0; lane < LANES; lane++) {
        partial[0][lane] = 0.0f;
        for (int index = MOMENTS; index < BLOCK_LENGTH; index++) {
            partial[index][lane] = 0.0f;
        }
    }
    FoldLanes(partial[1], x1);
    FoldLanes(partial[2], x2);
    FoldLanes(partial[3], x3);
    FoldLanes(partial[4], xx);
    FoldLanes(partial[5], xy);
    FoldLanes(partial[6], xz);
    FoldLanes(partial[7], yy);
    FoldLanes(partial[8], yz);
    FoldLanes(partial[9], zz);
    FoldLanesProduct(partial[10], xx, x1);
    FoldLanesProduct(partial[11], xx, x2);
    FoldLanesProduct(partial[12], xx, x3);
    FoldLanesProduct(partial[13], xy, x2);
    FoldLanesProduct(partial[14], xy, x3);
    FoldLanesProduct(partial[15], xz, x3);
    FoldLanesProduct(partial[16], yy, x2);
    FoldLanesProduct(partial[17], yy, x3);
    FoldLanesProduct(partial[18], yz, x3);
    FoldLanesProduct(partial[19], zz, x3);
    FoldLanesProduct(partial[20], xx, xx);
    FoldLanesProduct(partial[21], xx, xy);
    FoldLanesProduct(partial[22], xx, xz);
    FoldLanesProduct(partial[23], xx, yy);
    FoldLanesProduct(partial[24], xx, yz);
    FoldLanesProduct(partial[25], xx, zz);
    FoldLanesProduct(partial[26], xy, yy);
    FoldLanesProduct(partial[27], xy, yz);
    FoldLanesProduct(partial[28], xy, zz);
    FoldLanesProduct(partial[29], xz, zz);
    FoldLanesProduct(partial[30], yy, yy);
    FoldLanesProduct(partial[31], yy, yz);
    FoldLanesProduct(partial[32], yy, zz);
    FoldLanesProduct(partial[33], yz, zz);
    FoldLanesProduct(partial[34], zz, zz);
    for (int index = 0; index < BLOCK_LENGTH; index++) {
        block[index] += (partial[index][0] + partial[index][2]) + (partial[index][1] + partial[index][3]);
    }
}

/**
 * @brief The frame at the first sample (the first in the buffer while the sums are still
 * empty), scaled by its distance from the coverage centre (or from zero), so that the
 * sums start centred and of order one.
 */
static Frame FirstSampleFrame(const RumboOnlineCalibrator *const calibrator) {
    Frame frame;
    RumboVector first, fromCentre;
    for (int axis = 0; axis < 3; axis++) {
        first.array[axis] = calibrator->buffer[axis][0];
        frame.shift[axis] = first.array[axis];
        fromCentre.array[axis] = first.array[axis] - calibrator->coverageCentre[axis];
    }
    float length = sqrtf(RumboVectorDot(fromCentre, fromCentre));
    if ((length > 0.0f) == 0) {
        length = sqrtf(RumboVectorDot(first, first));
    }
    frame.inverseScale = (length > 0.0f) ? 1.0f / length : 1.0f;
    return frame;
}

/**
 * @brief Puts the calibrator's frame at the first sample (FirstSampleFrame).
 */
static void StartFrame(RumboOnlineCalibrator *const calibrator) {
    const Frame frame = FirstSampleFrame(calibrator);
    for (int axis = 0; axis < 3; axis++) {
        calibrator->shift[axis] = frame.shift[axis];
    }
    calibrator->inverseScale = frame.inverseScale;
}

/**
 * @brief Returns true before the first buffer joins the sums (the frame is not set yet).
 */
static int SumsAreEmpty(const RumboOnlineCalibrator *const calibrator) {
    return (calibrator->blockCount == 0) && (calibrator->total[0] == 0.0f);
}

#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
/**
 * @brief Adds the full buffer to the block sums and the coverage (the first time, after
 * putting the frame at the first sample), and the block to the totals when it is full.
 * @return RumboResultOk.
 */
static RumboResult EmptyBuffer(RumboOnlineCalibrator *const calibrator) {
    if (SumsAreEmpty(calibrator)) {
        StartFrame(calibrator);
    }
    AddBuffer(calibrator->block, calibrator->buffer[0], calibrator->buffer[1], calibrator->buffer[2], calibrator->shift, calibrator->inverseScale);
    RumboCoverageAddBatch(&calibrator->coverage, calibrator->buffer[0], calibrator->buffer[1], calibrator->buffer[2], calibrator->coverageCentre, BUFFER);
    calibrator->bufferCount = 0;
    calibrator->blockCount += BUFFER;
    if (calibrator->blockCount == RUMBO_ONLINE_CALIBRATOR_BLOCK_SIZE) {
        FoldBlock(calibrator);
    }
    return RumboResultOk;
}
#endif

/**
 * @brief Adds one raw magnetometer sample to the moments and the coverage.
 * @param calibrator Calibrator.
 * @param magnetometer Raw sample (any unit).
 * @return RumboResultOk, or RumboResultNonFiniteInput (the sample is ignored).
 */
RumboResult RumboOnlineCalibratorAddSample(RumboOnlineCalibrator *const calibrator, const RumboVector magnetometer) {
    const float x = magnetometer.axis.x;
    const float y = magnetometer.axis.y;
    const float z = magnetometer.axis.z;
#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
    // Written before the check: a refused sample's slot is not counted and is overwritten.
    const uint32_t slot = calibrator->bufferCount;
    calibrator->buffer[0][slot] = x;
    calibrator->buffer[1][slot] = y;
    calibrator->buffer[2][slot] = z;
    if (((x - x) + (y - y) + (z - z)) != 0.0f) { // NaN unless all three are finite
        return RumboResultNonFiniteInput;
    }
    calibrator->sampleCount++;
    calibrator->bufferCount = slot + 1;
    if (slot == (BUFFER - 1)) {
        return EmptyBuffer(calibrator);
    }
    return RumboResultOk;
#else
    if (((x - x) + (y - y) + (z - z)) != 0.0f) { // NaN unless all three are finite
        return RumboResultNonFiniteInput;
    }
    if (SumsAreEmpty(calibrator) && (calibrator->sampleCount == 0)) {
        calibrator->buffer[0][0] = x;
        calibrator->buffer[1][0] = y;
        calibrator->buffer[2][0] = z;
        StartFrame(calibrator);
    }
    const float s = calibrator->inverseScale;
    const float x1 = (x - calibrator->shift[0]) * s;
    const float x2 = (y - calibrator->shift[1]) * s;
    const float x3 = (z - calibrator->shift[2]) * s;
    const float xx = x1 * x1, xy = x1 * x2, xz = x1 * x3, yy = x2 * x2, yz = x2 * x3, zz = x3 * x3;
    float *const b = calibrator->block; // the moments in the order of the exponents table
    b[1] += x1; b[2] += x2; b[3] += x3;
    b[4] += xx; b[5] += xy; b[6] += xz; b[7] += yy; b[8] += yz; b[9] += zz;
    b[10] += xx * x1; b[11] += xx * x2; b[12] += xx * x3; b[13] += xy * x2; b[14] += xy * x3;
    b[15] += xz * x3; b[16] += yy * x2; b[17] += yy * x3; b[18] += yz * x3; b[19] += zz * x3;
    b[20] += xx * xx; b[21] += xx * xy; b[22] += xx * xz; b[23] += xx * yy; b[24] += xx * yz;
    b[25] += xx * zz; b[26] += xy * yy; b[27] += xy * yz; b[28] += xy * zz; b[29] += xz * zz;
    b[30] += yy * yy; b[31] += yy * yz; b[32] += yy * zz; b[33] += yz * zz; b[34] += zz * zz;
    const RumboVector direction = {.axis = {.x = x - calibrator->coverageCentre[0], .y = y - calibrator->coverageCentre[1], .z = z - calibrator->coverageCentre[2]}};
    RumboCoverageAdd(&calibrator->coverage, direction);
    calibrator->sampleCount++;
    if (++calibrator->blockCount == RUMBO_ONLINE_CALIBRATOR_BLOCK_SIZE) {
        FoldBlock(calibrator);
    }
    return RumboResultOk;
#endif
}

/**
 * @brief The frame of the sums, as StartFrame would set it before the first buffer
 * joins them, or the calibrator's.
 */
static Frame SolveFrame(const RumboOnlineCalibrator *const calibrator) {
    if (SumsAreEmpty(calibrator)) {
        return FirstSampleFrame(calibrator);
    }
    Frame frame;
    for (int axis = 0; axis < 3; axis++) {
        frame.shift[axis] = calibrator->shift[axis];
    }
    frame.inverseScale = calibrator->inverseScale;
    return frame;
}

/**
 * @brief The moments of every sample added, divided by the count, in the frame: the
 * totals, the block and the samples still in the buffer (added to a copy of the block;
 * the free slots hold the shift, which is 0 in the frame and adds nothing).
 */
static void GatherMoments(const RumboOnlineCalibrator *const calibrator, const Frame *const frame, float moments[MOMENTS]) {
    const uint32_t buffered = calibrator->bufferCount;
    float block[BLOCK_LENGTH];
    for (int index = 0; index < BLOCK_LENGTH; index++) {
        block[index] = calibrator->block[index];
    }
    float buffer[3][BUFFER];
    for (int axis = 0; axis < 3; axis++) {
        for (uint32_t sample = 0; sample < BUFFER; sample++) {
            buffer[axis][sample] = (sample < buffered) ? calibrator->buffer[axis][sample] : frame->shift[axis];
        }
    }
    AddBuffer(block, buffer[0], buffer[1], buffer[2], frame->shift, frame->inverseScale);
    const float count = calibrator->total[0] + (float) (calibrator->blockCount + buffered);
    for (int index = 0; index < MOMENTS; index++) {
        moments[index] = (calibrator->total[index] + block[index]) / count;
    }
    moments[0] = 1.0f;
}

/**
 * @brief Centres the moments on the mean and scales them to unit RMS distance from it
 * (DesignMoments.centred), keeping the mean, covariance and spread for the way back.
 * @return RumboResultOk, or RumboResultSamplesOnAPoint (no spread).
 */
static RumboResult CentreMoments(const float moments[MOMENTS], CentredMoments *const centred) {
    float *const mean = centred->mean;
    float *const covariance = centred->covariance;
    for (int axis = 0; axis < 3; axis++) {
        mean[axis] = moments[1 + axis];
    }
    covariance[0] = moments[4] - mean[0] * mean[0];
    covariance[1] = moments[5] - mean[0] * mean[1];
    covariance[2] = moments[6] - mean[0] * mean[2];
    covariance[3] = moments[5] - mean[0] * mean[1];
    covariance[4] = moments[7] - mean[1] * mean[1];
    covariance[5] = moments[8] - mean[1] * mean[2];
    covariance[6] = moments[6] - mean[0] * mean[2];
    covariance[7] = moments[8] - mean[1] * mean[2];
    covariance[8] = moments[9] - mean[2] * mean[2];
    const float trace = covariance[0] + covariance[4] + covariance[8];
    if ((trace > 0.0f) == 0) {
        return RumboResultSamplesOnAPoint;
    }
    centred->spread = sqrtf(trace);
    const float gain = 1.0f / centred->spread;
    const float offset[3] = {-mean[0] * gain, -mean[1] * gain, -mean[2] * gain};
    ChangeFrame(moments, gain, offset, centred->moments);
    return RumboResultOk;
}

/**
 * @brief Refuses a point, a line or a plane from the eigenvalues of the covariance
 * (rumbo.fit.quadric.check_spread), and gives the smallest of them.
 * @return RumboResultOk, RumboResultSamplesOnAPoint, ...OnALine or ...OnAPlane.
 */
static RumboResult CheckSpread(const float covariance[9], float *const smallestVariance) {
    float matrix[9];
    for (int index = 0; index < 9; index++) {
        matrix[index] = covariance[index];
    }
    float eigenvalues[3];
    float eigenvectors[9];
    RumboLinearAlgebraEigenSymmetric(matrix, 3, eigenvalues, eigenvectors);
    float smallest = eigenvalues[0], middle = eigenvalues[1], largest = eigenvalues[2];
    if (smallest > middle) {
        const float swap = smallest;
        smallest = middle;
        middle = swap;
    }
    if (middle > largest) {
        const float swap = middle;
        middle = largest;
        largest = swap;
    }
    if (smallest > middle) {
        const float swap = smallest;
        smallest = middle;
        middle = swap;
    }
    *smallestVariance = smallest;
    if ((largest > 0.0f) == 0) {
        return RumboResultSamplesOnAPoint;
    }
    if (middle < FLATNESS_LIMIT * largest) {
        return RumboResultSamplesOnALine;
    }
    if (smallest < FLATNESS_LIMIT * largest) {
        return RumboResultSamplesOnAPlane;
    }
    return RumboResultOk;
}

/**
 * @brief The 10×10 scatter matrix Σ v vᵀ of the design vector v (divided by the count),
 * row-major: each entry is one of the moments.
 */
static void ScatterMatrix(const float moments[MOMENTS], float scatter[DESIGN_TERMS * DESIGN_TERMS]) {
    for (int i = 0; i < DESIGN_TERMS; i++) {
        for (int j = 0; j < DESIGN_TERMS; j++) {
            const int index = MonomialIndex(designExponents[i][0] + designExponents[j][0], designExponents[i][1] + designExponents[j][1],
                                            designExponents[i][2] + designExponents[j][2]);
            scatter[i * DESIGN_TERMS + j] = designCoefficients[i] * designCoefficients[j] * moments[index];
        }
    }
}

/**
 * @brief The corrected moments of adjusted least squares are C(s) = M + s·first + s²·second:
 * each moment Σ y1^a y2^b y3^c becomes Σ He_a(y1) He_b(y2) He_c(y3) (rumbo.fit.als), whose
 * expectation is the noise-free moment when s is the noise variance. Reads only the
 * uncorrected moments: first and second are separate arrays.
 */
static void CorrectionTerms(const float moments[MOMENTS], float first[MOMENTS], float second[MOMENTS]) {
    for (int index = 0; index < MOMENTS; index++) {
        const int p = exponents[index][0];
        const int q = exponents[index][1];
        const int r = exponents[index][2];
        float terms[3] = {0.0f, 0.0f, 0.0f}; // coefficients of s⁰ (the moment itself), s¹ and s²
        for (int i = 0; i <= p; i++) {
            for (int j = 0; j <= q; j++) {
                for (int k = 0; k <= r; k++) {
                    const float weight = hermite[p][i] * hermite[q][j] * hermite[r][k];
                    if (weight != 0.0f) { // then p − i, q − j and r − k are even
                        terms[(p + q + r - i - j - k) / 2] += weight * moments[MonomialIndex(i, j, k)];
                    }
                }
            }
        }
        first[index] = terms[1];
        second[index] = terms[2];
    }
}

/**
 * @brief matrix ← L⁻¹ matrix L⁻ᵀ (symmetric 10×10, row-major; L from Cholesky), then
 * symmetrised against rounding.
 */
static void Congruence(const float lower[DESIGN_TERMS * DESIGN_TERMS], float matrix[DESIGN_TERMS * DESIGN_TERMS]) {
    for (int column = 0; column < DESIGN_TERMS; column++) { // L⁻¹ X, column by column
        float vector[DESIGN_TERMS];
        for (int i = 0; i < DESIGN_TERMS; i++) {
            vector[i] = matrix[i * DESIGN_TERMS + column];
        }
        RumboLinearAlgebraSolveLower(lower, DESIGN_TERMS, vector);
        for (int i = 0; i < DESIGN_TERMS; i++) {
            matrix[i * DESIGN_TERMS + column] = vector[i];
        }
    }
    for (int row = 0; row < DESIGN_TERMS; row++) { // (L⁻¹ X) L⁻ᵀ, row by row
        RumboLinearAlgebraSolveLower(lower, DESIGN_TERMS, &matrix[row * DESIGN_TERMS]);
    }
    for (int i = 0; i < DESIGN_TERMS; i++) {
        for (int j = i + 1; j < DESIGN_TERMS; j++) {
            const float mean = 0.5f * (matrix[i * DESIGN_TERMS + j] + matrix[j * DESIGN_TERMS + i]);
            matrix[i * DESIGN_TERMS + j] = mean;
            matrix[j * DESIGN_TERMS + i] = mean;
        }
    }
}

/**
 * @brief The largest eigenvalue of a symmetric 10×10 matrix (destroyed) and, if vector is
 * not NULL, its unit eigenvector (Jacobi rotations).
 */
static float LargestEigenpair(float matrix[DESIGN_TERMS * DESIGN_TERMS], float vector[DESIGN_TERMS]) {
    float eigenvalues[DESIGN_TERMS];
    float eigenvectors[DESIGN_TERMS * DESIGN_TERMS];
    RumboLinearAlgebraEigenSymmetric(matrix, DESIGN_TERMS, eigenvalues, (vector != NULL) ? eigenvectors : NULL);
    int best = 0;
    for (int i = 1; i < DESIGN_TERMS; i++) {
        if (eigenvalues[i] > eigenvalues[best]) {
            best = i;
        }
    }
    if (vector != NULL) {
        for (int i = 0; i < DESIGN_TERMS; i++) {
            vector[i] = eigenvectors[i * DESIGN_TERMS + best];
        }
    }
    return eigenvalues[best];
}

/**
 * @brief Samples without noise (to float's resolution): the scatter matrix is singular and
 * the quadric is its null vector, the eigenvector of its smallest eigenvalue (s = 0).
 * @return RumboResultOk.
 */
static RumboResult NullVector(const float moments[MOMENTS], float quadric[DESIGN_TERMS]) {
    float scatter[DESIGN_TERMS * DESIGN_TERMS];
    ScatterMatrix(moments, scatter);
    for (int i = 0; i < DESIGN_TERMS * DESIGN_TERMS; i++) {
        scatter[i] = -scatter[i]; // the smallest eigenvalue as the largest
    }
    (void) LargestEigenpair(scatter, quadric);
    return RumboResultOk;
}

/**
 * @brief Adjusted least squares on centred moments (rumbo.fit.als.fit_als, shape "full"):
 * the corrected scatter S_als(s) = S − s N1 + s² N2 (S the scatter matrix of the moments,
 * −N1 and N2 that of their correction terms) is singular at the noise variance s, the
 * smallest root of λ_min(S_als(s)) = 0, approached from s = 0 by NOISE_ITERATIONS steps
 * of s ← 1 / μ_max(L⁻¹ (N1 − s N2) L⁻ᵀ) with S = L Lᵀ; the quadric is the null vector
 * L⁻ᵀ w (w the eigenvector of μ_max). Unlike Li–Griffiths' fit it does not force an
 * ellipsoid: the quadric may be none (refused after this step).
 * @param largestNoiseVariance The smallest variance of the samples: the root is below it.
 * @return RumboResultOk, or RumboResultNotAnEllipsoid (no root below it).
 */
static RumboResult FitQuadricAdjusted(const float moments[MOMENTS], const float largestNoiseVariance, float quadric[DESIGN_TERMS]) {
    float lower[DESIGN_TERMS * DESIGN_TERMS];
    ScatterMatrix(moments, lower);
    if (RumboLinearAlgebraCholesky(lower, DESIGN_TERMS) == 0) {
        return NullVector(moments, quadric);
    }
    float linear[DESIGN_TERMS * DESIGN_TERMS]; // L⁻¹ N1 L⁻ᵀ
    float quadratic[DESIGN_TERMS * DESIGN_TERMS]; // L⁻¹ N2 L⁻ᵀ
    {
        float first[MOMENTS], second[MOMENTS];
        CorrectionTerms(moments, first, second);
        ScatterMatrix(first, linear);
        ScatterMatrix(second, quadratic);
    }
    for (int i = 0; i < DESIGN_TERMS * DESIGN_TERMS; i++) {
        linear[i] = -linear[i];
    }
    Congruence(lower, linear);
    Congruence(lower, quadratic);
    float noise = 0.0f;
    float vector[DESIGN_TERMS];
    for (int iteration = 0; iteration < NOISE_ITERATIONS; iteration++) {
        float matrix[DESIGN_TERMS * DESIGN_TERMS];
        for (int i = 0; i < DESIGN_TERMS * DESIGN_TERMS; i++) {
            matrix[i] = linear[i] - noise * quadratic[i];
        }
        const float largest = LargestEigenpair(matrix, (iteration == (NOISE_ITERATIONS - 1)) ? vector : NULL);
        if ((largest > 0.0f) == 0) {
            return RumboResultNotAnEllipsoid;
        }
        noise = 1.0f / largest;
    }
    if ((noise <= largestNoiseVariance) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    RumboLinearAlgebraSolveLowerTransposed(lower, DESIGN_TERMS, vector);
    for (int i = 0; i < DESIGN_TERMS; i++) {
        quadric[i] = vector[i];
    }
    return RumboResultOk;
}

/**
 * @brief Reduces the scatter matrix of the moments to its quadratic terms:
 * M = S11 - S12 S22⁻¹ S21, with X = S22⁻¹ S21.
 * @return 1, or 0 if S22 (the linear terms and the constant) is not positive definite.
 */
static int ReduceScatter(const float moments[MOMENTS], ReducedScatter *const reduced) {
    float scatter[DESIGN_TERMS * DESIGN_TERMS];
    ScatterMatrix(moments, scatter);
    float s22[16];
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 4; j++) {
            s22[i * 4 + j] = scatter[(6 + i) * DESIGN_TERMS + 6 + j];
        }
    }
    if (RumboLinearAlgebraCholesky(s22, 4) == 0) {
        return 0;
    }
    float (*const x)[4] = reduced->linear;
    for (int column = 0; column < 6; column++) {
        for (int i = 0; i < 4; i++) {
            x[column][i] = scatter[(6 + i) * DESIGN_TERMS + column];
        }
        RumboLinearAlgebraSolveLower(s22, 4, x[column]);
        RumboLinearAlgebraSolveLowerTransposed(s22, 4, x[column]);
    }
    reduced->trace = 0.0f;
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            float value = scatter[i * DESIGN_TERMS + j];
            for (int k = 0; k < 4; k++) {
                value -= 0.5f * (scatter[i * DESIGN_TERMS + 6 + k] * x[j][k] + scatter[j * DESIGN_TERMS + 6 + k] * x[i][k]);
            }
            reduced->matrix[i * 6 + j] = value;
        }
        reduced->trace += reduced->matrix[i * 6 + i];
    }
    return 1;
}

/**
 * @brief The constraint 4J - I² = 1 (k = 4): C = [[-1, 1, 1], [1, -1, 1], [1, 1, -1]] ⊕ -4 I.
 */
static void ConstraintMatrix(float constraint[36]) {
    for (int i = 0; i < 36; i++) {
        constraint[i] = 0.0f;
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            constraint[i * 6 + j] = (i == j) ? -1.0f : 1.0f;
        }
        constraint[(3 + i) * 6 + 3 + i] = -4.0f;
    }
}

/**
 * @brief M v = λ C v has one positive λ (C has one positive eigenvalue). For σ < 0 between
 * the negative λs and it, M - σC = L Lᵀ is positive definite: factors it, trying
 * σ = -10⁻³, -10⁻⁵ and 0 times trace(M).
 * @return 1, or 0 if no shift gives a positive definite matrix.
 */
static int FactorShifted(const ReducedScatter *const reduced, const float constraint[36], float lower[36]) {
    static const float shifts[3] = {1e-3f, 1e-5f, 0.0f};
    int factored = 0;
    for (int attempt = 0; (attempt < 3) && (factored == 0); attempt++) {
        const float sigma = -shifts[attempt] * reduced->trace;
        for (int i = 0; i < 36; i++) {
            lower[i] = reduced->matrix[i] - sigma * constraint[i];
        }
        factored = RumboLinearAlgebraCholesky(lower, 6);
    }
    return factored;
}

/**
 * @brief The generalised eigenproblem as the symmetric L⁻¹ C L⁻ᵀ w = w / (λ - σ), whose
 * largest eigenvalue is the λ sought: quadratic = v = L⁻ᵀ w.
 * @return 1, or 0 if that eigenvalue is not positive (no ellipsoid).
 */
static int LargestEigenvector(const float lower[36], const float constraint[36], float quadratic[6]) {
    float transformed[36];
    for (int column = 0; column < 6; column++) { // L⁻¹ C, column by column
        float vector[6];
        for (int i = 0; i < 6; i++) {
            vector[i] = constraint[i * 6 + column];
        }
        RumboLinearAlgebraSolveLower(lower, 6, vector);
        for (int i = 0; i < 6; i++) {
            transformed[i * 6 + column] = vector[i];
        }
    }
    for (int row = 0; row < 6; row++) { // (L⁻¹ C) L⁻ᵀ, row by row
        RumboLinearAlgebraSolveLower(lower, 6, &transformed[row * 6]);
    }
    for (int i = 0; i < 6; i++) {
        for (int j = i + 1; j < 6; j++) {
            const float mean = 0.5f * (transformed[i * 6 + j] + transformed[j * 6 + i]);
            transformed[i * 6 + j] = mean;
            transformed[j * 6 + i] = mean;
        }
    }
    float eigenvalues[6];
    float eigenvectors[36];
    RumboLinearAlgebraEigenSymmetric(transformed, 6, eigenvalues, eigenvectors);
    int best = 0;
    for (int i = 1; i < 6; i++) {
        if (eigenvalues[i] > eigenvalues[best]) {
            best = i;
        }
    }
    if ((eigenvalues[best] > 0.0f) == 0) {
        return 0;
    }
    for (int i = 0; i < 6; i++) {
        quadratic[i] = eigenvectors[i * 6 + best];
    }
    RumboLinearAlgebraSolveLowerTransposed(lower, 6, quadratic);
    return 1;
}

/**
 * @brief Li–Griffiths' ellipsoid-specific algebraic fit on centred moments: the quadric
 * coefficients p of the design vector v (pᵀ v = 0 on the surface), the quadratic ones
 * from the constrained eigenproblem, the linear ones and the constant from them (-X p).
 * @return RumboResultOk, or RumboResultNotAnEllipsoid.
 */
static RumboResult FitQuadricLiGriffiths(const float moments[MOMENTS], const float largestNoiseVariance, float quadric[DESIGN_TERMS]) {
    (void) largestNoiseVariance;
    ReducedScatter reduced;
    if (ReduceScatter(moments, &reduced) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    float constraint[36];
    ConstraintMatrix(constraint);
    float lower[36];
    if (FactorShifted(&reduced, constraint, lower) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    if (LargestEigenvector(lower, constraint, quadric) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    for (int i = 0; i < 4; i++) {
        float value = 0.0f;
        for (int j = 0; j < 6; j++) {
            value -= reduced.linear[j][i] * quadric[j];
        }
        quadric[6 + i] = value;
    }
    return RumboResultOk;
}

/**
 * @brief The quadric zᵀ Q z + 2 uᵀ z + d = 0 as an ellipsoid (centre and shape).
 * @return RumboResultOk, or RumboResultNotAnEllipsoid (no centre, or a degenerate level).
 */
static RumboResult QuadricToEllipsoid(const float quadric[DESIGN_TERMS], Ellipsoid *const ellipsoid) {
    const float *const p = quadric;
    float *const centre = ellipsoid->centre;
    const float quadratic[3][3] = {{p[0], p[5], p[4]}, {p[5], p[1], p[3]}, {p[4], p[3], p[2]}};
    const float negativeLinear[3] = {-p[6], -p[7], -p[8]};
    if (RumboLinearAlgebraSolve3(quadratic, negativeLinear, centre) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    float level = -p[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            level += centre[i] * quadratic[i][j] * centre[j];
        }
    }
    if ((level != 0.0f) == 0 || isfinite(level) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            ellipsoid->shape[i][j] = quadratic[i][j] / level;
        }
    }
    return RumboResultOk;
}

/**
 * @brief Maps the ellipsoid of the centred frame onto a sphere of radius fieldStrength in
 * raw units: K = F · shape^(1/2) / rawSpread, b = raw position of the centre (the centred
 * frame is y = (raw - rawMean) / rawSpread).
 * @return RumboResultOk, or RumboResultNotAnEllipsoid (shape not positive definite, or a
 * result that does not fit in float).
 */
static RumboResult CalibrationFromEllipsoid(const Frame *const frame, const CentredMoments *const centred, const Ellipsoid *const ellipsoid,
                                            const float fieldStrength, RumboCalibration *const calibration) {
    const float (*const shape)[3] = ellipsoid->shape;
    float matrix[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            matrix[i * 3 + j] = 0.5f * (shape[i][j] + shape[j][i]);
        }
    }
    float eigenvalues[3];
    float eigenvectors[9];
    RumboLinearAlgebraEigenSymmetric(matrix, 3, eigenvalues, eigenvectors);
    for (int i = 0; i < 3; i++) {
        if ((eigenvalues[i] > 0.0f) == 0) {
            return RumboResultNotAnEllipsoid;
        }
        eigenvalues[i] = sqrtf(eigenvalues[i]);
    }
    const float rawSpread = centred->spread / frame->inverseScale;
    for (int i = 0; i < 3; i++) {
        calibration->hardIronOffset[i] = frame->shift[i] + (centred->mean[i] + centred->spread * ellipsoid->centre[i]) / frame->inverseScale;
        for (int j = 0; j < 3; j++) {
            float value = 0.0f;
            for (int k = 0; k < 3; k++) {
                value += eigenvectors[i * 3 + k] * eigenvalues[k] * eigenvectors[j * 3 + k];
            }
            calibration->softIronMatrix[i][j] = fieldStrength * value / rawSpread;
        }
    }
    return CalibrationIsFinite(calibration) ? RumboResultOk : RumboResultNotAnEllipsoid;
}

/**
 * @brief Returns true if every number of the calibration is finite.
 */
static int CalibrationIsFinite(const RumboCalibration *const calibration) {
    for (int i = 0; i < 3; i++) {
        if (isfinite(calibration->hardIronOffset[i]) == 0) {
            return 0;
        }
        for (int j = 0; j < 3; j++) {
            if (isfinite(calibration->softIronMatrix[i][j]) == 0) {
                return 0;
            }
        }
    }
    return 1;
}

/**
 * @brief Solve's steps with the quadric fit given: moments of every sample → centred
 * moments (and the refusal of a point, a line or a plane) → the quadric (fit) → centre
 * and shape (refused unless an ellipsoid) → calibration, written only on success.
 */
static RumboResult SolveWith(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, const QuadricFit fit, RumboCalibration *const calibration) {
    if ((calibrator == NULL) || (calibration == NULL)) {
        return RumboResultNullPointer;
    }
    if ((fieldStrength > 0.0f) == 0 || isfinite(fieldStrength) == 0) {
        return RumboResultInvalidFieldStrength;
    }
    if (calibrator->sampleCount < RUMBO_ONLINE_CALIBRATOR_MINIMUM_SAMPLES) {
        return RumboResultNotEnoughSamples;
    }
    const Frame frame = SolveFrame(calibrator);
    CentredMoments centred;
    {
        float moments[MOMENTS];
        GatherMoments(calibrator, &frame, moments);
        const RumboResult result = CentreMoments(moments, &centred);
        if (result != RumboResultOk) {
            return result;
        }
    }
    float smallestVariance;
    RumboResult result = CheckSpread(centred.covariance, &smallestVariance);
    if (result != RumboResultOk) {
        return result;
    }
    // Every step from here on takes any 35 moments, centred: the fit corrects them for the
    // noise (adjusted least squares) or not (Li–Griffiths).
    float quadric[DESIGN_TERMS];
    result = fit(centred.moments, smallestVariance / (centred.spread * centred.spread), quadric);
    if (result != RumboResultOk) {
        return result;
    }
    Ellipsoid ellipsoid;
    result = QuadricToEllipsoid(quadric, &ellipsoid);
    if (result != RumboResultOk) {
        return result;
    }
    RumboCalibration fitted;
    result = CalibrationFromEllipsoid(&frame, &centred, &ellipsoid, fieldStrength, &fitted);
    if (result != RumboResultOk) {
        return result;
    }
    *calibration = fitted;
    return RumboResultOk;
}

/**
 * @brief Fits the ellipsoid to every sample added so far and maps it onto a sphere of
 * radius fieldStrength: the calibration Python's
 * EllipsoidCalibrator(field_strength=fieldStrength).fit(samples) returns (adjusted least
 * squares, symmetric K).
 *
 * Adjusted least squares removes the bias the noise gives every algebraic fit (percents
 * of the field when the samples cover a band, as on a vehicle that tilts ±30°): it
 * estimates the noise variance from the same moments (a fixed number of 10×10
 * eigenproblems) and does not force an ellipsoid, so samples that determine none give
 * RumboResultNotAnEllipsoid.
 *
 * @param calibrator Calibrator (not modified: Solve may be called any number of times).
 * @param fieldStrength Radius of the calibrated sphere (1 for unit output, or the local
 * field strength in the output unit).
 * @param calibration Result, written only on success.
 * @return RumboResultOk; RumboResultNullPointer; RumboResultInvalidFieldStrength;
 * RumboResultNotEnoughSamples (fewer than 10); RumboResultSamplesOnAPoint, ...OnALine,
 * ...OnAPlane (rotate the sensor through more orientations); RumboResultNotAnEllipsoid
 * (no ellipsoid fits: a disturbance, or too narrow a band of directions for the noise).
 */
RumboResult RumboOnlineCalibratorSolve(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, RumboCalibration *const calibration) {
    return SolveWith(calibrator, fieldStrength, FitQuadricAdjusted, calibration);
}

/**
 * @brief Solve with Li–Griffiths' ellipsoid-specific fit instead: Python's
 * EllipsoidCalibrator(estimator="li-griffiths", field_strength=fieldStrength). Biased by
 * the noise (see Solve), but an ellipsoid whenever the samples span three dimensions.
 * Linked only if called. Same parameters and results as Solve.
 */
RumboResult RumboOnlineCalibratorSolveLiGriffiths(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, RumboCalibration *const calibration) {
    return SolveWith(calibrator, fieldStrength, FitQuadricLiGriffiths, calibration);
}

/**
 * @brief Returns the number of samples added.
 */
uint32_t RumboOnlineCalibratorSampleCount(const RumboOnlineCalibrator *const calibrator) {
    return calibrator->sampleCount;
}

/**
 * @brief Returns the fraction of the 100 equal-area cells of directions (about the
 * coverage centre) that hold a sample; Python's quality thresholds: above 0.65 good.
 */
float RumboOnlineCalibratorCoverageFraction(const RumboOnlineCalibrator *const calibrator) {
    RumboCoverage coverage = calibrator->coverage; // with the samples still in the buffer
    RumboCoverageAddBatch(&coverage, calibrator->buffer[0], calibrator->buffer[1], calibrator->buffer[2], calibrator->coverageCentre,
                          (int) calibrator->bufferCount);
    return RumboCoverageFraction(&coverage);
}

//------------------------------------------------------------------------------
// End of file
