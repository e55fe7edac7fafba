/**
 * @file RumboMoments.c
 * @brief The 35 moments of the ellipsoid fit (see RumboMoments.h): the sums of the
 * online calibrator (rumbo.fit.accumulate), their change of frame, centring and scatter
 * matrix (rumbo.fit.moments).
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboFlash.h"
#include "RumboMoments.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Number of moments, buffered samples, block sums length, design terms (shorter
 * names for this file), and the lanes of the partial sums of a buffer (4: one SSE or NEON
 * register of floats).
 */
#define MOMENTS (RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS)
#define BUFFER (RUMBO_ONLINE_CALIBRATOR_BUFFER_SIZE)
#define BLOCK_LENGTH (RUMBO_ONLINE_CALIBRATOR_BLOCK_LENGTH)
#define DESIGN_TERMS (RUMBO_MOMENTS_DESIGN_TERMS)
#define LANES (4)

/**
 * @brief Compile-time checks: the buffer is whole groups of lanes and divides the block,
 * and the block sums hold the moments in whole groups of lanes.
 */
typedef char BufferDividesBlock[((RUMBO_ONLINE_CALIBRATOR_BLOCK_SIZE % BUFFER) == 0) ? 1 : -1];
typedef char BlockLengthIsWholeLanes[((BLOCK_LENGTH % LANES) == 0) && (BLOCK_LENGTH >= MOMENTS) ? 1 : -1];
#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
typedef char BufferIsWholeLanes[((BUFFER % LANES) == 0) ? 1 : -1];
#endif

/**
 * @brief The frame moves when the mean is more than 1/8 of the spread from the shift
 * (squared: 1/64) or the spread leaves [1/2, 2] of the scale (squared: [1/4, 4]).
 */
#define MAXIMUM_MEAN_OFFSET_SQUARED (1.0f / 64.0f)
#define MINIMUM_SPREAD_SQUARED (0.25f)
#define MAXIMUM_SPREAD_SQUARED (4.0f)

/**
 * @brief Exponents (i, j, k) of each moment Σ y1^i y2^j y3^k: by degree, then i and j descending.
 */
const unsigned char rumboMomentsExponents[MOMENTS][3] RUMBO_FLASH = {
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
static const float binomial[5][5] RUMBO_FLASH = {
    {1.0f, 0.0f, 0.0f, 0.0f, 0.0f},
    {1.0f, 1.0f, 0.0f, 0.0f, 0.0f},
    {1.0f, 2.0f, 1.0f, 0.0f, 0.0f},
    {1.0f, 3.0f, 3.0f, 1.0f, 0.0f},
    {1.0f, 4.0f, 6.0f, 4.0f, 1.0f},
};

/**
 * @brief The design vector v(y) = [y1², y2², y3², 2y2y3, 2y1y3, 2y1y2, 2y1, 2y2, 2y3, 1]
 * (RUMBO_MOMENTS_DESIGN_TERMS): exponents and coefficient of each term.
 */
static const unsigned char designExponents[DESIGN_TERMS][3] RUMBO_FLASH = {
    {2, 0, 0}, {0, 2, 0}, {0, 0, 2}, {0, 1, 1}, {1, 0, 1}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0},
};
static const float designCoefficients[DESIGN_TERMS] RUMBO_FLASH = {1.0f, 1.0f, 1.0f, 2.0f, 2.0f, 2.0f, 2.0f, 2.0f, 2.0f, 1.0f};

//------------------------------------------------------------------------------
// Function declarations

#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
static inline void FoldLanes(float partial[LANES], const float a[BUFFER]);
static inline void FoldLanesProduct(float partial[LANES], const float a[BUFFER], const float b[BUFFER]);
static void AddBuffer(float block[BLOCK_LENGTH], const float raw1[BUFFER], const float raw2[BUFFER], const float raw3[BUFFER], const float shift[3], const float inverseScale);
#endif
static RumboMomentsFrame FirstSampleFrame(const RumboOnlineCalibrator *const calibrator);

//------------------------------------------------------------------------------
// Functions

/**
 * @brief The moments of y' = gain · y + offset from those of y (exact change of
 * variables by the binomial expansion).
 */
void RumboMomentsChangeFrame(const float *const source, const float gain, const float offset[3], float *const destination) {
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
        const int p = RumboFlashByte(&rumboMomentsExponents[index][0]);
        const int q = RumboFlashByte(&rumboMomentsExponents[index][1]);
        const int r = RumboFlashByte(&rumboMomentsExponents[index][2]);
        float sum = 0.0f;
        for (int i = 0; i <= p; i++) {
            for (int j = 0; j <= q; j++) {
                for (int k = 0; k <= r; k++) {
                    const float weight = RumboFlashFloat(&binomial[p][i]) * RumboFlashFloat(&binomial[q][j]) * RumboFlashFloat(&binomial[r][k]) * gainPower[i + j + k] *
                                         offsetPower[0][p - i] * offsetPower[1][q - j] * offsetPower[2][r - k];
                    sum += weight * source[RumboMomentsIndex(i, j, k)];
                }
            }
        }
        destination[index] = sum;
    }
}

/**
 * @brief Adds the block sums to the totals and moves the frame to the data if they drifted.
 */
void RumboMomentsFoldBlock(RumboOnlineCalibrator *const calibrator) {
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
    RumboMomentsChangeFrame(calibrator->total, newInverseScale / calibrator->inverseScale, offset, moved);
    for (int index = 0; index < MOMENTS; index++) {
        calibrator->total[index] = moved[index];
    }
    calibrator->inverseScale = newInverseScale;
}

#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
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

#endif

/**
 * @brief The frame at the first sample (the first in the buffer while the sums are still
 * empty), scaled by its distance from the coverage centre (or from zero), so that the
 * sums start centred and of order one.
 */
static RumboMomentsFrame FirstSampleFrame(const RumboOnlineCalibrator *const calibrator) {
    RumboMomentsFrame frame;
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
void RumboMomentsStartFrame(RumboOnlineCalibrator *const calibrator) {
    const RumboMomentsFrame frame = FirstSampleFrame(calibrator);
    for (int axis = 0; axis < 3; axis++) {
        calibrator->shift[axis] = frame.shift[axis];
    }
    calibrator->inverseScale = frame.inverseScale;
}

#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
/**
 * @brief Adds the full buffer to the block sums and the coverage (the first time, after
 * putting the frame at the first sample), and the block to the totals when it is full.
 * @return RumboResultOk.
 */
RUMBO_NOT_INLINED RumboResult RumboMomentsEmptyBuffer(RumboOnlineCalibrator *const calibrator) {
    if (RumboMomentsSumsAreEmpty(calibrator)) {
        RumboMomentsStartFrame(calibrator);
    }
    AddBuffer(calibrator->block, calibrator->buffer[0], calibrator->buffer[1], calibrator->buffer[2], calibrator->shift, calibrator->inverseScale);
    RumboCoverageAddBatch(&calibrator->coverage, calibrator->buffer[0], calibrator->buffer[1], calibrator->buffer[2], calibrator->coverageCentre, BUFFER);
    calibrator->bufferCount = 0;
    calibrator->blockCount += BUFFER;
    if (calibrator->blockCount == RUMBO_ONLINE_CALIBRATOR_BLOCK_SIZE) {
        RumboMomentsFoldBlock(calibrator);
    }
    return RumboResultOk;
}
#endif

/**
 * @brief The frame of the sums, as RumboMomentsStartFrame would set it before the first buffer
 * joins them, or the calibrator's.
 */
RumboMomentsFrame RumboMomentsSolveFrame(const RumboOnlineCalibrator *const calibrator) {
    if (RumboMomentsSumsAreEmpty(calibrator)) {
        return FirstSampleFrame(calibrator);
    }
    RumboMomentsFrame frame;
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
void RumboMomentsGather(const RumboOnlineCalibrator *const calibrator, const RumboMomentsFrame *const frame, float moments[MOMENTS]) {
    const uint32_t buffered = calibrator->bufferCount;
#if RUMBO_ONLINE_CALIBRATOR_VECTORISED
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
#else
    (void) frame; // the straight-line path adds each sample at once: the buffer is empty
    const float *const block = calibrator->block;
#endif
    const float count = calibrator->total[0] + (float) (calibrator->blockCount + buffered);
    for (int index = 0; index < MOMENTS; index++) {
        moments[index] = (calibrator->total[index] + block[index]) / count;
    }
    moments[0] = 1.0f;
}

/**
 * @brief Centres the moments on the mean and scales them to unit RMS distance from it
 * (DesignMoments.centred), keeping the mean and spread for the way back; the covariance
 * (of y in the frame) for the spread check.
 * @return RumboResultOk, or RumboResultSamplesOnAPoint (no spread).
 */
RumboResult RumboMomentsCentre(const float moments[MOMENTS], float covariance[9], RumboMomentsCentred *const centred) {
    float *const mean = centred->mean;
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
    RumboMomentsChangeFrame(moments, gain, offset, centred->moments);
    return RumboResultOk;
}

/**
 * @brief The 10×10 scatter matrix Σ v vᵀ of the design vector v (divided by the count),
 * row-major: each entry is one of the moments.
 */
void RumboMomentsScatter(const float moments[MOMENTS], float scatter[DESIGN_TERMS * DESIGN_TERMS]) {
    for (int i = 0; i < DESIGN_TERMS; i++) {
        for (int j = 0; j < DESIGN_TERMS; j++) {
            scatter[i * DESIGN_TERMS + j] = RumboMomentsScatterEntry(moments, i, j);
        }
    }
}

/**
 * @brief Entry (i, j) of the scatter matrix of RumboMomentsScatter, without the matrix.
 */
float RumboMomentsScatterEntry(const float moments[MOMENTS], const int i, const int j) {
    const int index = RumboMomentsIndex(RumboFlashByte(&designExponents[i][0]) + RumboFlashByte(&designExponents[j][0]),
                                        RumboFlashByte(&designExponents[i][1]) + RumboFlashByte(&designExponents[j][1]),
                                        RumboFlashByte(&designExponents[i][2]) + RumboFlashByte(&designExponents[j][2]));
    return RumboFlashFloat(&designCoefficients[i]) * RumboFlashFloat(&designCoefficients[j]) * moments[index];
}

/**
 * @brief Exponents (a, b, c) of the monomial of scatter entry (i, j) and its coefficient
 * (1, 2 or 4): entry = coefficient · Σ y1^a y2^b y3^c.
 */
float RumboMomentsScatterMonomial(const int i, const int j, int exponents[3]) {
    for (int axis = 0; axis < 3; axis++) {
        exponents[axis] = RumboFlashByte(&designExponents[i][axis]) + RumboFlashByte(&designExponents[j][axis]);
    }
    return RumboFlashFloat(&designCoefficients[i]) * RumboFlashFloat(&designCoefficients[j]);
}

//------------------------------------------------------------------------------
// End of file
