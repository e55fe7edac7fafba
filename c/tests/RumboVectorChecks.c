/**
 * @file RumboVectorChecks.c
 * @brief The check of one shared test vector against the C library, the same on the
 * build machine (RumboTests.c) and on the microcontrollers (c/firmware).
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboVectorChecks.h"
#include <string.h>

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Value written into outputs before a call that must fail: it must survive.
 */
#define SENTINEL (-12345.0f)

//------------------------------------------------------------------------------
// Function declarations

static void Worst(RumboChecks *const checks, const RumboCheckError error, const float ratio);
static uint32_t Start(const RumboChecks *const checks);
static void Stop(RumboChecks *const checks, const RumboCheckTimed timed, const uint32_t start, const int counted);
static void Begin(RumboChecks *const checks, const RumboCheckKind kind, int *const failures);
static void End(RumboChecks *const checks, const RumboCheckKind kind, const int failures);
static RumboVector Vector(const float values[3]);
static RumboVector FromNed(const RumboVector ned, const RumboFrame frame);
static float CircularDifference(const float a, const float b);

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Starts a tally: no checks yet; measures the cost of reading the clock.
 */
void RumboChecksInitialise(RumboChecks *const checks, const RumboCheckTolerances tolerances, void (*const fail)(void *const context, const char *const what, const char *const name),
                           uint32_t (*const clock)(void), void *const context) {
    memset(checks, 0, sizeof(*checks));
    checks->tolerances = tolerances;
    checks->fail = fail;
    checks->clock = clock;
    checks->context = context;
    if (clock != NULL) {
        uint32_t cost = UINT32_MAX;
        for (int attempt = 0; attempt < 4; attempt++) {
            const uint32_t start = clock();
            const uint32_t elapsed = clock() - start;
            cost = (elapsed < cost) ? elapsed : cost;
        }
        checks->clockCost = cost;
    }
}

/**
 * @brief Counts one check, and reports it through the fail hook if condition is false.
 */
void RumboChecksCondition(RumboChecks *const checks, const int condition, const char *const what, const char *const name) {
    checks->checks++;
    if (condition == 0) {
        checks->failures++;
        checks->fail(checks->context, what, name);
    }
}

static void Worst(RumboChecks *const checks, const RumboCheckError error, const float ratio) {
    checks->worst[error] = (ratio > checks->worst[error]) ? ratio : checks->worst[error];
}

static uint32_t Start(const RumboChecks *const checks) {
    return (checks->clock != NULL) ? checks->clock() : 0;
}

/**
 * @brief Adds the call started at start to the timing of timed, if counted (Ok vectors).
 */
static void Stop(RumboChecks *const checks, const RumboCheckTimed timed, const uint32_t start, const int counted) {
    if ((checks->clock == NULL) || (counted == 0)) {
        return;
    }
    const uint32_t elapsed = checks->clock() - start - checks->clockCost;
    RumboCheckTiming *const timing = &checks->timing[timed];
    timing->calls++;
    timing->total += elapsed;
    timing->longest = (elapsed > timing->longest) ? elapsed : timing->longest;
}

static void Begin(RumboChecks *const checks, const RumboCheckKind kind, int *const failures) {
    checks->vectors[kind]++;
    *failures = checks->failures;
}

static void End(RumboChecks *const checks, const RumboCheckKind kind, const int failures) {
    checks->vectorsPassed[kind] += (checks->failures == failures);
}

static RumboVector Vector(const float values[3]) {
    const RumboVector vector = {.axis = {.x = values[0], .y = values[1], .z = values[2]}};
    return vector;
}

/**
 * @brief The vector expressed in another axis convention (inverse of RumboVectorToNed).
 */
static RumboVector FromNed(const RumboVector ned, const RumboFrame frame) {
    RumboVector result = ned;
    if (frame == RumboFrameEnu) {
        result.axis.x = ned.axis.y;
        result.axis.y = ned.axis.x;
        result.axis.z = -ned.axis.z;
    } else if (frame == RumboFrameNwu) {
        result.axis.y = -ned.axis.y;
        result.axis.z = -ned.axis.z;
    }
    return result;
}

static float CircularDifference(const float a, const float b) {
    const float difference = (float) fabsf(a - b);
    return (difference > 180.0f) ? 360.0f - difference : difference;
}

/**
 * @brief RumboCalibrationApply: the result, the value within the relative tolerance, and
 * an untouched output on failure.
 */
void RumboChecksApply(RumboChecks *const checks, const RumboApplyCase *const vector) {
    int failures;
    Begin(checks, RumboCheckKindApply, &failures);
    RumboCalibration calibration;
    memcpy(calibration.hardIronOffset, vector->hardIronOffset, sizeof(calibration.hardIronOffset));
    memcpy(calibration.softIronMatrix, vector->softIronMatrix, sizeof(calibration.softIronMatrix));
    RumboVector calibrated = {.axis = {.x = SENTINEL, .y = SENTINEL, .z = SENTINEL}};
    const uint32_t start = Start(checks);
    const RumboResult result = RumboCalibrationApply(&calibration, Vector(vector->raw), &calibrated);
    Stop(checks, RumboCheckTimedApply, start, vector->result == RumboResultOk);
    RumboChecksCondition(checks, result == vector->result, "apply result", vector->name);
    if (vector->result == RumboResultOk) {
        const float size = sqrtf(vector->calibrated[0] * vector->calibrated[0] + vector->calibrated[1] * vector->calibrated[1] +
                                 vector->calibrated[2] * vector->calibrated[2]);
        for (int axis = 0; axis < 3; axis++) {
            const float error = (float) fabsf(calibrated.array[axis] - vector->calibrated[axis]) / (checks->tolerances.applyRelative * size);
            Worst(checks, RumboCheckErrorApply, error);
            RumboChecksCondition(checks, error <= 1.0f, "apply value", vector->name);
        }
    } else {
        RumboChecksCondition(checks, calibrated.axis.x == SENTINEL && calibrated.axis.y == SENTINEL && calibrated.axis.z == SENTINEL, "apply output untouched", vector->name);
    }
    End(checks, RumboCheckKindApply, failures);
}

/**
 * @brief RumboHeadingTiltCompensated then RumboHeadingTrue, in each axis convention: the
 * result, the heading on the circle within the tolerance and in [0, 360), and an
 * untouched output on failure.
 */
void RumboChecksHeading(RumboChecks *const checks, const RumboHeadingCase *const vector) {
    static const RumboFrame frames[3] = {RumboFrameNed, RumboFrameEnu, RumboFrameNwu};
    int failures;
    Begin(checks, RumboCheckKindHeading, &failures);
    for (int frame = 0; frame < 3; frame++) {
        const RumboVector accelerometer = FromNed(Vector(vector->accelerometer), frames[frame]);
        const RumboVector magnetometer = FromNed(Vector(vector->magnetometer), frames[frame]);
        float magnetic = SENTINEL;
        const uint32_t start = Start(checks);
        const RumboResult result = RumboHeadingTiltCompensated(accelerometer, magnetometer, frames[frame], &magnetic);
        Stop(checks, RumboCheckTimedHeading, start, vector->result == RumboResultOk);
        RumboChecksCondition(checks, result == vector->result, "heading result", vector->name);
        if (vector->result != RumboResultOk) {
            RumboChecksCondition(checks, magnetic == SENTINEL, "heading output untouched", vector->name);
            continue;
        }
        float heading = SENTINEL;
        RumboChecksCondition(checks, RumboHeadingTrue(magnetic, vector->declinationDegrees, &heading) == RumboResultOk, "true heading result", vector->name);
        RumboChecksCondition(checks, (heading >= 0.0f) && (heading < 360.0f), "heading in [0, 360)", vector->name);
        const float error = CircularDifference(heading, vector->headingDegrees) / checks->tolerances.headingDegrees;
        Worst(checks, RumboCheckErrorHeading, error);
        RumboChecksCondition(checks, error <= 1.0f, "heading value", vector->name);
    }
    End(checks, RumboCheckKindHeading, failures);
}

/**
 * @brief RumboAttitudeTriad: the result, the quaternion within the tolerance (q and -q
 * equal) with w ≥ 0, and an untouched output on failure.
 */
void RumboChecksTriad(RumboChecks *const checks, const RumboTriadCase *const vector) {
    int failures;
    Begin(checks, RumboCheckKindTriad, &failures);
    RumboQuaternion quaternion = {.array = {SENTINEL, SENTINEL, SENTINEL, SENTINEL}};
    const uint32_t start = Start(checks);
    const RumboResult result = RumboAttitudeTriad(Vector(vector->accelerometer), Vector(vector->magnetometer), RumboFrameNed, &quaternion);
    Stop(checks, RumboCheckTimedTriad, start, vector->result == RumboResultOk);
    RumboChecksCondition(checks, result == vector->result, "TRIAD result", vector->name);
    if (vector->result != RumboResultOk) {
        RumboChecksCondition(checks, quaternion.element.w == SENTINEL, "TRIAD output untouched", vector->name);
    } else {
        float same = 0.0f;
        float opposite = 0.0f;
        for (int i = 0; i < 4; i++) {
            const float minus = (float) fabsf(quaternion.array[i] - vector->quaternion[i]);
            const float plus = (float) fabsf(quaternion.array[i] + vector->quaternion[i]);
            same = (minus > same) ? minus : same;
            opposite = (plus > opposite) ? plus : opposite;
        }
        const float error = (same < opposite) ? same : opposite;
        Worst(checks, RumboCheckErrorTriad, error / checks->tolerances.triadAbsolute);
        RumboChecksCondition(checks, error <= checks->tolerances.triadAbsolute, "TRIAD quaternion", vector->name);
        RumboChecksCondition(checks, quaternion.element.w >= 0.0f, "TRIAD w >= 0", vector->name);
    }
    End(checks, RumboCheckKindTriad, failures);
}

/**
 * @brief RumboCoverageCell: exactly the cell of Python's SphereCells(100).
 */
void RumboChecksCoverage(RumboChecks *const checks, const RumboCoverageCase *const vector) {
    int failures;
    Begin(checks, RumboCheckKindCoverage, &failures);
    RumboChecksCondition(checks, RumboCoverageCell(Vector(vector->direction)) == vector->cell, "coverage cell", "coverage vector");
    End(checks, RumboCheckKindCoverage, failures);
}

/**
 * @brief The online calibrator fed the vector's samples in order: each AddSample result
 * (non-finite samples refused), the count, Solve's result, offset and matrix within the
 * tolerances, the coverage cells within their slack, an untouched output on failure, a
 * second Solve identical to the first (the state is unchanged), and refused field
 * strengths.
 */
void RumboChecksOnline(RumboChecks *const checks, const RumboOnlineCase *const vector, const RumboCheckSampleReader read, void *const source) {
    int failures;
    Begin(checks, RumboCheckKindOnline, &failures);
    const int ok = (vector->result == RumboResultOk);
    RumboOnlineCalibrator calibrator;
    RumboOnlineCalibratorInitialise(&calibrator, Vector(vector->coverageCentre));
    int rejected = 0;
    for (int sample = 0; sample < vector->numberOfSamples; sample++) {
        float values[3];
        if (read(source, values) == 0) {
            RumboChecksCondition(checks, 0, "sample missing", vector->name);
            break;
        }
        const RumboVector raw = Vector(values);
        const uint32_t start = Start(checks);
        const RumboResult added = RumboOnlineCalibratorAddSample(&calibrator, raw);
        Stop(checks, RumboCheckTimedAddSample, start, ok);
        RumboChecksCondition(checks, added == (RumboVectorIsFinite(raw) ? RumboResultOk : RumboResultNonFiniteInput), "AddSample result", vector->name);
        rejected += (added != RumboResultOk);
    }
    RumboChecksCondition(checks, RumboOnlineCalibratorSampleCount(&calibrator) == (uint32_t) (vector->numberOfSamples - rejected), "sample count", vector->name);
    RumboCalibration calibration;
    calibration.hardIronOffset[0] = SENTINEL;
    const uint32_t start = Start(checks);
    const RumboResult result = RumboOnlineCalibratorSolve(&calibrator, vector->fieldStrength, &calibration);
    Stop(checks, RumboCheckTimedSolve, start, ok);
    RumboChecksCondition(checks, result == vector->result, "Solve result", vector->name);
    if (result != RumboResultOk) {
        RumboChecksCondition(checks, calibration.hardIronOffset[0] == SENTINEL, "Solve output untouched", vector->name);
        End(checks, RumboCheckKindOnline, failures);
        return;
    }
    float largest = 0.0f;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            const float size = (float) fabsf(vector->softIronMatrix[i][j]);
            largest = (size > largest) ? size : largest;
        }
    }
    for (int i = 0; i < 3; i++) {
        const float offsetError = (float) fabsf(calibration.hardIronOffset[i] - vector->hardIronOffset[i]) / (checks->tolerances.onlineOffsetRelativeToField * vector->fieldMagnitude);
        Worst(checks, RumboCheckErrorOnlineOffset, offsetError);
        RumboChecksCondition(checks, offsetError <= 1.0f, "offset", vector->name);
        for (int j = 0; j < 3; j++) {
            const float matrixError = (float) fabsf(calibration.softIronMatrix[i][j] - vector->softIronMatrix[i][j]) / (checks->tolerances.onlineMatrixRelative * largest);
            Worst(checks, RumboCheckErrorOnlineMatrix, matrixError);
            RumboChecksCondition(checks, matrixError <= 1.0f, "soft iron", vector->name);
        }
    }
    const float cells = RumboOnlineCalibratorCoverageFraction(&calibrator) * (float) RUMBO_COVERAGE_NUMBER_OF_CELLS;
    const int difference = (int) (cells + 0.5f) - vector->coverageCells;
    RumboChecksCondition(checks, (difference <= checks->tolerances.onlineCoverageCells) && (-difference <= checks->tolerances.onlineCoverageCells), "coverage cells", vector->name);
    RumboCalibration again;
    RumboChecksCondition(checks, RumboOnlineCalibratorSolve(&calibrator, vector->fieldStrength, &again) == RumboResultOk && memcmp(&again, &calibration, sizeof(again)) == 0,
          "Solve leaves the state unchanged", vector->name);
    RumboChecksCondition(checks, RumboOnlineCalibratorSolve(&calibrator, -1.0f, &again) == RumboResultInvalidFieldStrength, "negative field strength", vector->name);
    RumboChecksCondition(checks, RumboOnlineCalibratorSolve(&calibrator, NAN, &again) == RumboResultInvalidFieldStrength, "NaN field strength", vector->name);
    End(checks, RumboCheckKindOnline, failures);
}

//------------------------------------------------------------------------------
// End of file
