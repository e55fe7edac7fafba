/**
 * @file RumboOnlineCalibrator.c
 * @brief On-board hard- and soft-iron calibration: every sample updates the fourth-order
 * moments of the Li–Griffiths ellipsoid fit in fixed memory; Solve runs the same fit as
 * Python's rumbo.EllipsoidCalibrator (shape "full", matrix "symmetric") on demand.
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
static RumboResult FitCentred(const float *const centred, float centre[3], float shape[3][3]);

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
 * @brief Puts the frame at the first sample (the first in the buffer while the sums are
 * still empty), scaled by its distance from the coverage centre (or from zero), so that
 * the sums start centred and of order one.
 */
static void StartFrame(RumboOnlineCalibrator *const calibrator) {
    RumboVector first, fromCentre;
    for (int axis = 0; axis < 3; axis++) {
        first.array[axis] = calibrator->buffer[axis][0];
        calibrator->shift[axis] = first.array[axis];
        fromCentre.array[axis] = first.array[axis] - calibrator->coverageCentre[axis];
    }
    float length = sqrtf(RumboVectorDot(fromCentre, fromCentre));
    if ((length > 0.0f) == 0) {
        length = sqrtf(RumboVectorDot(first, first));
    }
    calibrator->inverseScale = (length > 0.0f) ? 1.0f / length : 1.0f;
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
 * @brief Li–Griffiths fit on centred moments (divided by the count): the ellipsoid
 * (y - centre)ᵀ shape (y - centre) = 1 in the centred frame.
 */
static RumboResult FitCentred(const float *const centred, float centre[3], float shape[3][3]) {
    float scatter[DESIGN_TERMS][DESIGN_TERMS];
    for (int i = 0; i < DESIGN_TERMS; i++) {
        for (int j = 0; j < DESIGN_TERMS; j++) {
            const int index = MonomialIndex(designExponents[i][0] + designExponents[j][0], designExponents[i][1] + designExponents[j][1],
                                            designExponents[i][2] + designExponents[j][2]);
            scatter[i][j] = designCoefficients[i] * designCoefficients[j] * centred[index];
        }
    }
    // Reduce to the quadratic terms: M = S11 - S12 S22⁻¹ S21, with X = S22⁻¹ S21.
    float s22[16];
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 4; j++) {
            s22[i * 4 + j] = scatter[6 + i][6 + j];
        }
    }
    if (RumboLinearAlgebraCholesky(s22, 4) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    float x[6][4];
    for (int column = 0; column < 6; column++) {
        for (int i = 0; i < 4; i++) {
            x[column][i] = scatter[6 + i][column];
        }
        RumboLinearAlgebraSolveLower(s22, 4, x[column]);
        RumboLinearAlgebraSolveLowerTransposed(s22, 4, x[column]);
    }
    float reduced[36];
    float trace = 0.0f;
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            float value = scatter[i][j];
            for (int k = 0; k < 4; k++) {
                value -= 0.5f * (scatter[i][6 + k] * x[j][k] + scatter[j][6 + k] * x[i][k]);
            }
            reduced[i * 6 + j] = value;
        }
        trace += reduced[i * 6 + i];
    }
    // Constraint 4J - I² = 1 (k = 4): C = [[-1, 1, 1], [1, -1, 1], [1, 1, -1]] ⊕ -4 I.
    float constraint[36];
    for (int i = 0; i < 36; i++) {
        constraint[i] = 0.0f;
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            constraint[i * 6 + j] = (i == j) ? -1.0f : 1.0f;
        }
        constraint[(3 + i) * 6 + 3 + i] = -4.0f;
    }
    // M v = λ C v has one positive λ (C has one positive eigenvalue). For σ < 0 between the
    // negative λs and it, M - σC = L Lᵀ is positive definite and the problem becomes the
    // symmetric L⁻¹ C L⁻ᵀ w = w / (λ - σ), v = L⁻ᵀ w, whose largest eigenvalue is the one sought.
    static const float shifts[3] = {1e-3f, 1e-5f, 0.0f};
    float lower[36];
    int factored = 0;
    for (int attempt = 0; (attempt < 3) && (factored == 0); attempt++) {
        const float sigma = -shifts[attempt] * trace;
        for (int i = 0; i < 36; i++) {
            lower[i] = reduced[i] - sigma * constraint[i];
        }
        factored = RumboLinearAlgebraCholesky(lower, 6);
    }
    if (factored == 0) {
        return RumboResultNotAnEllipsoid;
    }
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
        return RumboResultNotAnEllipsoid;
    }
    float p[DESIGN_TERMS];
    for (int i = 0; i < 6; i++) {
        p[i] = eigenvectors[i * 6 + best];
    }
    RumboLinearAlgebraSolveLowerTransposed(lower, 6, p);
    for (int i = 0; i < 4; i++) {
        float value = 0.0f;
        for (int j = 0; j < 6; j++) {
            value -= x[j][i] * p[j];
        }
        p[6 + i] = value;
    }
    // The quadric yᵀ Q y + 2 uᵀ y + d = 0 → centre and shape.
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
            shape[i][j] = quadratic[i][j] / level;
        }
    }
    return RumboResultOk;
}

/**
 * @brief Fits the ellipsoid to every sample added so far and maps it onto a sphere of
 * radius fieldStrength: the calibration Python's
 * EllipsoidCalibrator(field_strength=fieldStrength).fit(samples) returns (symmetric K).
 * @param calibrator Calibrator (not modified: Solve may be called any number of times).
 * @param fieldStrength Radius of the calibrated sphere (1 for unit output, or the local
 * field strength in the output unit).
 * @param calibration Result, written only on success.
 * @return RumboResultOk; RumboResultNullPointer; RumboResultInvalidFieldStrength;
 * RumboResultNotEnoughSamples (fewer than 10); RumboResultSamplesOnAPoint, ...OnALine,
 * ...OnAPlane (rotate the sensor through more orientations); RumboResultNotAnEllipsoid.
 */
RumboResult RumboOnlineCalibratorSolve(const RumboOnlineCalibrator *const calibrator, const float fieldStrength, RumboCalibration *const calibration) {
    if ((calibrator == NULL) || (calibration == NULL)) {
        return RumboResultNullPointer;
    }
    if ((fieldStrength > 0.0f) == 0 || isfinite(fieldStrength) == 0) {
        return RumboResultInvalidFieldStrength;
    }
    if (calibrator->sampleCount < RUMBO_ONLINE_CALIBRATOR_MINIMUM_SAMPLES) {
        return RumboResultNotEnoughSamples;
    }
    // Fewer than 12 samples: the frame is set when the first buffer joins the sums; set it
    // on a copy here.
    RumboOnlineCalibrator started;
    const RumboOnlineCalibrator *state = calibrator;
    if (SumsAreEmpty(calibrator)) {
        started = *calibrator;
        StartFrame(&started);
        state = &started;
    }
    // The samples still in the buffer join a copy of the block; the free slots hold the
    // shift, which is 0 in the frame and adds nothing.
    const uint32_t buffered = state->bufferCount;
    float block[BLOCK_LENGTH];
    for (int index = 0; index < BLOCK_LENGTH; index++) {
        block[index] = state->block[index];
    }
    float buffer[3][BUFFER];
    for (int axis = 0; axis < 3; axis++) {
        for (uint32_t sample = 0; sample < BUFFER; sample++) {
            buffer[axis][sample] = (sample < buffered) ? state->buffer[axis][sample] : state->shift[axis];
        }
    }
    AddBuffer(block, buffer[0], buffer[1], buffer[2], state->shift, state->inverseScale);
    const float count = state->total[0] + (float) (state->blockCount + buffered);
    float moments[MOMENTS];
    for (int index = 0; index < MOMENTS; index++) {
        moments[index] = (state->total[index] + block[index]) / count;
    }
    moments[0] = 1.0f;
    // Centre on the mean, scale to unit RMS distance from it (DesignMoments.centred).
    const float mean[3] = {moments[1], moments[2], moments[3]};
    float covariance[9] = {
        moments[4] - mean[0] * mean[0], moments[5] - mean[0] * mean[1], moments[6] - mean[0] * mean[2],
        moments[5] - mean[0] * mean[1], moments[7] - mean[1] * mean[1], moments[8] - mean[1] * mean[2],
        moments[6] - mean[0] * mean[2], moments[8] - mean[1] * mean[2], moments[9] - mean[2] * mean[2],
    };
    const float trace = covariance[0] + covariance[4] + covariance[8];
    if ((trace > 0.0f) == 0) {
        return RumboResultSamplesOnAPoint;
    }
    const float spread = sqrtf(trace);
    const float gain = 1.0f / spread;
    const float offset[3] = {-mean[0] * gain, -mean[1] * gain, -mean[2] * gain};
    float centred[MOMENTS];
    ChangeFrame(moments, gain, offset, centred);
    // Refuse a point, a line or a plane (rumbo.fit.quadric.check_spread).
    float eigenvalues[3];
    float eigenvectors[9];
    RumboLinearAlgebraEigenSymmetric(covariance, 3, eigenvalues, eigenvectors);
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
    if ((largest > 0.0f) == 0) {
        return RumboResultSamplesOnAPoint;
    }
    if (middle < FLATNESS_LIMIT * largest) {
        return RumboResultSamplesOnALine;
    }
    if (smallest < FLATNESS_LIMIT * largest) {
        return RumboResultSamplesOnAPlane;
    }
    float centre[3];
    float shape[3][3];
    const RumboResult result = FitCentred(centred, centre, shape);
    if (result != RumboResultOk) {
        return result;
    }
    // K = F · shape^(1/2) in raw units: the centred frame is y = (raw - rawMean) / rawSpread.
    float matrix[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            matrix[i * 3 + j] = 0.5f * (shape[i][j] + shape[j][i]);
        }
    }
    RumboLinearAlgebraEigenSymmetric(matrix, 3, eigenvalues, eigenvectors);
    for (int i = 0; i < 3; i++) {
        if ((eigenvalues[i] > 0.0f) == 0) {
            return RumboResultNotAnEllipsoid;
        }
        eigenvalues[i] = sqrtf(eigenvalues[i]);
    }
    const float rawSpread = spread / state->inverseScale;
    RumboCalibration fitted;
    for (int i = 0; i < 3; i++) {
        fitted.hardIronOffset[i] = state->shift[i] + (mean[i] + spread * centre[i]) / state->inverseScale;
        for (int j = 0; j < 3; j++) {
            float value = 0.0f;
            for (int k = 0; k < 3; k++) {
                value += eigenvectors[i * 3 + k] * eigenvalues[k] * eigenvectors[j * 3 + k];
            }
            fitted.softIronMatrix[i][j] = fieldStrength * value / rawSpread;
        }
    }
    for (int i = 0; i < 3; i++) {
        if (isfinite(fitted.hardIronOffset[i]) == 0) {
            return RumboResultNotAnEllipsoid;
        }
        for (int j = 0; j < 3; j++) {
            if (isfinite(fitted.softIronMatrix[i][j]) == 0) {
                return RumboResultNotAnEllipsoid;
            }
        }
    }
    *calibration = fitted;
    return RumboResultOk;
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
