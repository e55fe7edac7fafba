/**
 * @file RumboTests.c
 * @brief Checks the C library against every shared test vector (generated from the
 * Python reference by tools/make_vectors.py) with the checks the microcontrollers run
 * too (RumboVectorChecks.c), and a few closed-form properties.
 * Exit status 0 when every check passes.
 */

//------------------------------------------------------------------------------
// Includes

#include "../Rumbo/Rumbo.h"
#include "RumboTestVectors.h"
#include "RumboVectorChecks.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

//------------------------------------------------------------------------------
// Definitions

#define COUNT(array) ((int) (sizeof(array) / sizeof((array)[0])))

/**
 * @brief Value written into outputs before a call that must fail: it must survive.
 */
#define SENTINEL (-12345.0f)

/**
 * @brief The next sample of an online vector's array.
 */
typedef struct {
    const float (*samples)[3];
    int next;
} ArraySamples;

//------------------------------------------------------------------------------
// Functions

static void Fail(void *const context, const char *const what, const char *const name) {
    (void) context;
    printf("FAIL: %s [%s]\n", what, name);
}

static void Check(RumboChecks *const checks, const int condition, const char *const what, const char *const name) {
    RumboChecksCondition(checks, condition, what, name);
}

static RumboVector Vector(const float values[3]) {
    const RumboVector vector = {.axis = {.x = values[0], .y = values[1], .z = values[2]}};
    return vector;
}

static void Name(char name[RUMBO_CHECK_NAME_LENGTH], const char *const source) {
    strncpy(name, source, RUMBO_CHECK_NAME_LENGTH - 1);
    name[RUMBO_CHECK_NAME_LENGTH - 1] = '\0';
}

static int ReadArraySample(void *const source, float sample[3]) {
    ArraySamples *const samples = source;
    memcpy(sample, samples->samples[samples->next++], 3 * sizeof(float));
    return 1;
}

static void TestApply(RumboChecks *const checks) {
    for (int index = 0; index < COUNT(applyVectors); index++) {
        const ApplyVector *const vector = &applyVectors[index];
        RumboApplyCase testCase;
        Name(testCase.name, vector->name);
        memcpy(testCase.hardIronOffset, vector->hardIronOffset, sizeof(testCase.hardIronOffset));
        memcpy(testCase.softIronMatrix, vector->softIronMatrix, sizeof(testCase.softIronMatrix));
        memcpy(testCase.raw, vector->raw, sizeof(testCase.raw));
        testCase.result = vector->result;
        memcpy(testCase.calibrated, vector->calibrated, sizeof(testCase.calibrated));
        RumboChecksApply(checks, &testCase);
    }
    RumboVector calibrated;
    Check(checks, RumboCalibrationApply(NULL, Vector(applyVectors[0].raw), &calibrated) == RumboResultNullPointer, "apply NULL", "calibration");
}

static void TestHeading(RumboChecks *const checks) {
    for (int index = 0; index < COUNT(headingVectors); index++) {
        const HeadingVector *const vector = &headingVectors[index];
        RumboHeadingCase testCase;
        Name(testCase.name, vector->name);
        memcpy(testCase.accelerometer, vector->accelerometer, sizeof(testCase.accelerometer));
        memcpy(testCase.magnetometer, vector->magnetometer, sizeof(testCase.magnetometer));
        testCase.declinationDegrees = vector->declinationDegrees;
        testCase.result = vector->result;
        testCase.headingDegrees = vector->headingDegrees;
        RumboChecksHeading(checks, &testCase);
    }
    float heading = SENTINEL;
    Check(checks, RumboHeadingTrue(10.0f, NAN, &heading) == RumboResultNonFiniteInput && heading == SENTINEL, "NaN declination", "true heading");
    Check(checks, RumboHeadingTrue(355.0f, 5.0f, &heading) == RumboResultOk && heading == 0.0f, "355 + 5 wraps to 0", "true heading");
    Check(checks, RumboHeadingTrue(-1e-6f, 0.0f, &heading) == RumboResultOk && heading >= 0.0f && heading < 360.0f, "tiny negative wraps into [0, 360)",
          "true heading");
    Check(checks, RumboHeadingTiltCompensated(Vector(headingVectors[0].accelerometer), Vector(headingVectors[0].magnetometer), RumboFrameNed, NULL) ==
                      RumboResultNullPointer,
          "heading NULL", "heading");
}

static void TestTriad(RumboChecks *const checks) {
    for (int index = 0; index < COUNT(triadVectors); index++) {
        const TriadVector *const vector = &triadVectors[index];
        RumboTriadCase testCase;
        Name(testCase.name, vector->name);
        memcpy(testCase.accelerometer, vector->accelerometer, sizeof(testCase.accelerometer));
        memcpy(testCase.magnetometer, vector->magnetometer, sizeof(testCase.magnetometer));
        testCase.result = vector->result;
        memcpy(testCase.quaternion, vector->quaternion, sizeof(testCase.quaternion));
        RumboChecksTriad(checks, &testCase);
    }
}

static void TestCoverage(RumboChecks *const checks) {
    for (int index = 0; index < COUNT(coverageVectors); index++) {
        RumboCoverageCase testCase;
        memcpy(testCase.direction, coverageVectors[index].direction, sizeof(testCase.direction));
        testCase.cell = coverageVectors[index].cell;
        RumboChecksCoverage(checks, &testCase);
    }
    const float zero[3] = {0.0f, 0.0f, 0.0f};
    const float nan[3] = {NAN, 0.0f, 1.0f};
    Check(checks, RumboCoverageCell(Vector(zero)) == -1, "zero vector has no cell", "coverage");
    Check(checks, RumboCoverageCell(Vector(nan)) == -1, "NaN vector has no cell", "coverage");
    RumboCoverage coverage;
    RumboCoverageInitialise(&coverage);
    for (int index = 0; index < COUNT(coverageVectors); index++) {
        RumboCoverageAdd(&coverage, Vector(coverageVectors[index].direction));
    }
    int occupied[RUMBO_COVERAGE_NUMBER_OF_CELLS] = {0};
    int expected = 0;
    for (int index = 0; index < COUNT(coverageVectors); index++) {
        if (occupied[coverageVectors[index].cell] == 0) {
            expected++;
        }
        occupied[coverageVectors[index].cell] = 1;
    }
    Check(checks, RumboCoverageOccupiedCells(&coverage) == expected, "occupied cells", "coverage");
    // The batch marks exactly the cells of RumboCoverageAdd, ignores zero and NaN
    // directions and the entries past count (here: poison).
    RumboCoverage batched;
    RumboCoverageInitialise(&batched);
    const float centre[3] = {0.0f, 0.0f, 0.0f};
    for (int first = 0; first < COUNT(coverageVectors); first += RUMBO_COVERAGE_BATCH_SIZE) {
        float x[RUMBO_COVERAGE_BATCH_SIZE], y[RUMBO_COVERAGE_BATCH_SIZE], z[RUMBO_COVERAGE_BATCH_SIZE];
        const int count = (COUNT(coverageVectors) - first < RUMBO_COVERAGE_BATCH_SIZE) ? COUNT(coverageVectors) - first : RUMBO_COVERAGE_BATCH_SIZE;
        for (int index = 0; index < RUMBO_COVERAGE_BATCH_SIZE; index++) {
            const float *const direction = (index < count) ? coverageVectors[first + index].direction : nan;
            x[index] = direction[0];
            y[index] = direction[1];
            z[index] = direction[2];
        }
        RumboCoverageAddBatch(&batched, x, y, z, centre, count);
    }
    Check(checks, memcmp(&batched, &coverage, sizeof(coverage)) == 0, "batch marks the same cells", "coverage");
    const float mixed[3][RUMBO_COVERAGE_BATCH_SIZE] = {{0.0f, NAN, 1.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}};
    RumboCoverageInitialise(&batched);
    RumboCoverageAddBatch(&batched, mixed[0], mixed[1], mixed[2], centre, 3);
    Check(checks, RumboCoverageOccupiedCells(&batched) == 1, "batch ignores zero and NaN directions", "coverage");
}

/**
 * @brief Solve and the coverage include the samples still in the calibrator's buffer: the
 * fit does not depend on the order of the samples, so a rotated order (other samples in
 * the buffer) must give the same calibration up to rounding, and the same cells as
 * RumboCoverageAdd. With 20 … 31 samples, leaving out the buffered ones (up to 11) would
 * move the offset by far more than the 1e-3 of the field allowed here for float rounding.
 */
static void TestOnlineBuffer(RumboChecks *const checks) {
    // 10 and 11 samples (all still in the buffer) on the unit sphere about a centre 100
    // away: the exact fit is that centre and K = I; float rounding in a frame at the data
    // is ~1e-6, far below the 1e-3 allowed; moments about zero would lose it all (100⁴).
    for (int samples = RUMBO_ONLINE_CALIBRATOR_MINIMUM_SAMPLES; samples < RUMBO_ONLINE_CALIBRATOR_BUFFER_SIZE; samples++) {
        const float centre[3] = {100.0f, -60.0f, 30.0f};
        const RumboVector zero = {.axis = {.x = 0.0f, .y = 0.0f, .z = 0.0f}};
        RumboOnlineCalibrator calibrator;
        RumboOnlineCalibratorInitialise(&calibrator, zero);
        for (int index = 0; index < samples; index++) { // golden-spiral directions
            const float z = 1.0f - (2.0f * (float) index + 1.0f) / (float) samples;
            const float ring = sqrtf(1.0f - z * z);
            const float longitude = 2.39996323f * (float) index;
            const RumboVector raw = {.axis = {.x = centre[0] + ring * cosf(longitude), .y = centre[1] + ring * sinf(longitude), .z = centre[2] + z}};
            (void) RumboOnlineCalibratorAddSample(&calibrator, raw);
        }
        RumboCalibration calibration;
        Check(checks, RumboOnlineCalibratorSolve(&calibrator, 1.0f, &calibration) == RumboResultOk, "Solve", "10 or 11 samples");
        for (int i = 0; i < 3; i++) {
            Check(checks, fabsf(calibration.hardIronOffset[i] - centre[i]) <= 1e-3f, "offset", "10 or 11 samples");
            for (int j = 0; j < 3; j++) {
                Check(checks, fabsf(calibration.softIronMatrix[i][j] - ((i == j) ? 1.0f : 0.0f)) <= 1e-3f, "soft iron", "10 or 11 samples");
            }
        }
    }
    const OnlineVector *const vector = &onlineVectors[0];
    for (int samples = 20; samples < 32; samples++) {
        const int stride = vector->numberOfSamples / samples;
        RumboOnlineCalibrator inOrder, rotated;
        RumboOnlineCalibratorInitialise(&inOrder, Vector(vector->coverageCentre));
        RumboOnlineCalibratorInitialise(&rotated, Vector(vector->coverageCentre));
        RumboCoverage coverage;
        RumboCoverageInitialise(&coverage);
        for (int index = 0; index < samples; index++) {
            const RumboVector raw = Vector(vector->samples[index * stride]);
            (void) RumboOnlineCalibratorAddSample(&inOrder, raw);
            (void) RumboOnlineCalibratorAddSample(&rotated, Vector(vector->samples[((index + 5) % samples) * stride]));
            const RumboVector direction = {.axis = {.x = raw.axis.x - vector->coverageCentre[0], .y = raw.axis.y - vector->coverageCentre[1], .z = raw.axis.z - vector->coverageCentre[2]}};
            RumboCoverageAdd(&coverage, direction);
        }
        RumboCalibration first, second;
        Check(checks, RumboOnlineCalibratorSolve(&inOrder, vector->fieldStrength, &first) == RumboResultOk, "Solve", "buffered samples");
        Check(checks, RumboOnlineCalibratorSolve(&rotated, vector->fieldStrength, &second) == RumboResultOk, "Solve (rotated order)", "buffered samples");
        for (int axis = 0; axis < 3; axis++) {
            Check(checks, fabsf(first.hardIronOffset[axis] - second.hardIronOffset[axis]) <= 1e-3f * vector->fieldMagnitude, "order-independent offset", "buffered samples");
        }
        const float expected = RumboCoverageFraction(&coverage);
        Check(checks, RumboOnlineCalibratorCoverageFraction(&inOrder) == expected, "coverage with the buffer", "buffered samples");
        Check(checks, RumboOnlineCalibratorCoverageFraction(&rotated) == expected, "coverage with the buffer (rotated order)", "buffered samples");
    }
}

static void TestOnline(RumboChecks *const checks) {
    Check(checks, sizeof(RumboOnlineCalibrator) < 512, "state under 512 bytes", "online");
    for (int index = 0; index < COUNT(onlineVectors); index++) {
        const OnlineVector *const vector = &onlineVectors[index];
        RumboOnlineCase testCase;
        Name(testCase.name, vector->name);
        testCase.numberOfSamples = vector->numberOfSamples;
        testCase.fieldStrength = vector->fieldStrength;
        memcpy(testCase.coverageCentre, vector->coverageCentre, sizeof(testCase.coverageCentre));
        testCase.result = vector->result;
        memcpy(testCase.hardIronOffset, vector->hardIronOffset, sizeof(testCase.hardIronOffset));
        memcpy(testCase.softIronMatrix, vector->softIronMatrix, sizeof(testCase.softIronMatrix));
        testCase.fieldMagnitude = vector->fieldMagnitude;
        testCase.coverageCells = vector->coverageCells;
        ArraySamples samples = {vector->samples, 0};
        RumboChecksOnline(checks, &testCase, ReadArraySample, &samples);
    }
}

/**
 * @brief SolveLiGriffiths on every online vector against Python's estimator="li-griffiths"
 * fit of the same samples (the host only: the firmware checks run Solve).
 */
static void TestOnlineLiGriffiths(RumboChecks *const checks) {
    for (int index = 0; index < COUNT(onlineVectors); index++) {
        const OnlineVector *const vector = &onlineVectors[index];
        RumboOnlineCalibrator calibrator;
        RumboOnlineCalibratorInitialise(&calibrator, Vector(vector->coverageCentre));
        for (int sample = 0; sample < vector->numberOfSamples; sample++) {
            (void) RumboOnlineCalibratorAddSample(&calibrator, Vector(vector->samples[sample]));
        }
        RumboCalibration calibration;
        const RumboResult result = RumboOnlineCalibratorSolveLiGriffiths(&calibrator, vector->fieldStrength, &calibration);
        Check(checks, result == vector->liGriffithsResult, "SolveLiGriffiths result", vector->name);
        if ((result != RumboResultOk) || (vector->liGriffithsResult != RumboResultOk)) {
            continue;
        }
        float largest = 0.0f;
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) {
                const float size = fabsf(vector->liGriffithsSoftIronMatrix[i][j]);
                largest = (size > largest) ? size : largest;
            }
        }
        for (int i = 0; i < 3; i++) {
            Check(checks, fabsf(calibration.hardIronOffset[i] - vector->liGriffithsHardIronOffset[i]) <= ONLINE_OFFSET_TOLERANCE * vector->fieldMagnitude,
                  "Li-Griffiths offset", vector->name);
            for (int j = 0; j < 3; j++) {
                Check(checks, fabsf(calibration.softIronMatrix[i][j] - vector->liGriffithsSoftIronMatrix[i][j]) <= ONLINE_MATRIX_TOLERANCE * largest,
                      "Li-Griffiths soft iron", vector->name);
            }
        }
    }
}

static void TestResultStrings(RumboChecks *const checks) {
    for (int result = RumboResultOk; result <= RumboResultInvalidFieldStrength; result++) {
        Check(checks, strcmp(RumboResultToString((RumboResult) result), "unknown result") != 0, "every result has a message", "RumboResultToString");
    }
}

int main(void) {
    const RumboCheckTolerances tolerances = {APPLY_RELATIVE_TOLERANCE, HEADING_TOLERANCE_DEGREES, TRIAD_TOLERANCE, ONLINE_OFFSET_TOLERANCE,
                                             ONLINE_MATRIX_TOLERANCE, ONLINE_COVERAGE_CELLS_TOLERANCE};
    RumboChecks checks;
    RumboChecksInitialise(&checks, tolerances, Fail, NULL, NULL);
    TestApply(&checks);
    TestHeading(&checks);
    TestTriad(&checks);
    TestCoverage(&checks);
    TestOnline(&checks);
    TestOnlineLiGriffiths(&checks);
    TestOnlineBuffer(&checks);
    TestResultStrings(&checks);
    printf("RumboTests: %d checks, %d failures (%d apply, %d heading, %d TRIAD, %d coverage, %d online vectors)\n", checks.checks, checks.failures,
           COUNT(applyVectors), COUNT(headingVectors), COUNT(triadVectors), COUNT(coverageVectors), COUNT(onlineVectors));
    printf("RumboTests: largest error / tolerance: apply %.3f, heading %.3f, TRIAD %.3f, online offset %.3f, online soft iron %.3f\n",
           (double) checks.worst[RumboCheckErrorApply], (double) checks.worst[RumboCheckErrorHeading], (double) checks.worst[RumboCheckErrorTriad],
           (double) checks.worst[RumboCheckErrorOnlineOffset], (double) checks.worst[RumboCheckErrorOnlineMatrix]);
    return (checks.failures == 0) ? 0 : 1;
}

//------------------------------------------------------------------------------
// End of file
