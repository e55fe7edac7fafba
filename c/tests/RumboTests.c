/**
 * @file RumboTests.c
 * @brief Checks the C library against every shared test vector (generated from the
 * Python reference by tools/make_vectors.py) and a few closed-form properties.
 * Exit status 0 when every check passes.
 */

//------------------------------------------------------------------------------
// Includes

#include "../Rumbo/Rumbo.h"
#include "RumboTestVectors.h"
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

typedef struct {
    int checks;
    int failures;
    float worstApply; // largest error / tolerance seen, per kind
    float worstHeading;
    float worstTriad;
    float worstOffset;
    float worstMatrix;
} Tally;

//------------------------------------------------------------------------------
// Functions

static void Check(Tally *const tally, const int condition, const char *const what, const char *const name) {
    tally->checks++;
    if (condition == 0) {
        tally->failures++;
        printf("FAIL: %s [%s]\n", what, name);
    }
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
    const float difference = fabsf(a - b);
    return (difference > 180.0f) ? 360.0f - difference : difference;
}

static void TestApply(Tally *const tally) {
    for (int index = 0; index < COUNT(applyVectors); index++) {
        const ApplyVector *const vector = &applyVectors[index];
        RumboCalibration calibration;
        memcpy(calibration.hardIronOffset, vector->hardIronOffset, sizeof(calibration.hardIronOffset));
        memcpy(calibration.softIronMatrix, vector->softIronMatrix, sizeof(calibration.softIronMatrix));
        RumboVector calibrated = {.axis = {.x = SENTINEL, .y = SENTINEL, .z = SENTINEL}};
        const RumboResult result = RumboCalibrationApply(&calibration, Vector(vector->raw), &calibrated);
        Check(tally, result == vector->result, "apply result", vector->name);
        if (vector->result == RumboResultOk) {
            const float size = sqrtf(vector->calibrated[0] * vector->calibrated[0] + vector->calibrated[1] * vector->calibrated[1] +
                                     vector->calibrated[2] * vector->calibrated[2]);
            for (int axis = 0; axis < 3; axis++) {
                const float error = fabsf(calibrated.array[axis] - vector->calibrated[axis]) / (APPLY_RELATIVE_TOLERANCE * size);
                tally->worstApply = fmaxf(tally->worstApply, error);
                Check(tally, error <= 1.0f, "apply value", vector->name);
            }
        } else {
            Check(tally, calibrated.axis.x == SENTINEL && calibrated.axis.y == SENTINEL && calibrated.axis.z == SENTINEL, "apply output untouched",
                  vector->name);
        }
    }
    RumboVector calibrated;
    Check(tally, RumboCalibrationApply(NULL, Vector(applyVectors[0].raw), &calibrated) == RumboResultNullPointer, "apply NULL", "calibration");
}

static void TestHeading(Tally *const tally) {
    static const RumboFrame frames[3] = {RumboFrameNed, RumboFrameEnu, RumboFrameNwu};
    for (int index = 0; index < COUNT(headingVectors); index++) {
        const HeadingVector *const vector = &headingVectors[index];
        for (int frame = 0; frame < 3; frame++) {
            const RumboVector accelerometer = FromNed(Vector(vector->accelerometer), frames[frame]);
            const RumboVector magnetometer = FromNed(Vector(vector->magnetometer), frames[frame]);
            float magnetic = SENTINEL;
            const RumboResult result = RumboHeadingTiltCompensated(accelerometer, magnetometer, frames[frame], &magnetic);
            Check(tally, result == vector->result, "heading result", vector->name);
            if (vector->result != RumboResultOk) {
                Check(tally, magnetic == SENTINEL, "heading output untouched", vector->name);
                continue;
            }
            float heading = SENTINEL;
            Check(tally, RumboHeadingTrue(magnetic, vector->declinationDegrees, &heading) == RumboResultOk, "true heading result", vector->name);
            Check(tally, (heading >= 0.0f) && (heading < 360.0f), "heading in [0, 360)", vector->name);
            const float error = CircularDifference(heading, vector->headingDegrees) / HEADING_TOLERANCE_DEGREES;
            tally->worstHeading = fmaxf(tally->worstHeading, error);
            Check(tally, error <= 1.0f, "heading value", vector->name);
        }
    }
    float heading = SENTINEL;
    Check(tally, RumboHeadingTrue(10.0f, NAN, &heading) == RumboResultNonFiniteInput && heading == SENTINEL, "NaN declination", "true heading");
    Check(tally, RumboHeadingTrue(355.0f, 5.0f, &heading) == RumboResultOk && heading == 0.0f, "355 + 5 wraps to 0", "true heading");
    Check(tally, RumboHeadingTrue(-1e-6f, 0.0f, &heading) == RumboResultOk && heading >= 0.0f && heading < 360.0f, "tiny negative wraps into [0, 360)",
          "true heading");
    Check(tally, RumboHeadingTiltCompensated(Vector(headingVectors[0].accelerometer), Vector(headingVectors[0].magnetometer), RumboFrameNed, NULL) ==
                     RumboResultNullPointer,
          "heading NULL", "heading");
}

static void TestTriad(Tally *const tally) {
    for (int index = 0; index < COUNT(triadVectors); index++) {
        const TriadVector *const vector = &triadVectors[index];
        RumboQuaternion quaternion = {.array = {SENTINEL, SENTINEL, SENTINEL, SENTINEL}};
        const RumboResult result = RumboAttitudeTriad(Vector(vector->accelerometer), Vector(vector->magnetometer), RumboFrameNed, &quaternion);
        Check(tally, result == vector->result, "TRIAD result", vector->name);
        if (vector->result != RumboResultOk) {
            Check(tally, quaternion.element.w == SENTINEL, "TRIAD output untouched", vector->name);
            continue;
        }
        float same = 0.0f;
        float opposite = 0.0f;
        for (int i = 0; i < 4; i++) {
            same = fmaxf(same, fabsf(quaternion.array[i] - vector->quaternion[i]));
            opposite = fmaxf(opposite, fabsf(quaternion.array[i] + vector->quaternion[i]));
        }
        tally->worstTriad = fmaxf(tally->worstTriad, fminf(same, opposite) / TRIAD_TOLERANCE);
        Check(tally, fminf(same, opposite) <= TRIAD_TOLERANCE, "TRIAD quaternion", vector->name);
        Check(tally, quaternion.element.w >= 0.0f, "TRIAD w >= 0", vector->name);
    }
}

static void TestCoverage(Tally *const tally) {
    for (int index = 0; index < COUNT(coverageVectors); index++) {
        Check(tally, RumboCoverageCell(Vector(coverageVectors[index].direction)) == coverageVectors[index].cell, "coverage cell", "coverage vector");
    }
    const float zero[3] = {0.0f, 0.0f, 0.0f};
    const float nan[3] = {NAN, 0.0f, 1.0f};
    Check(tally, RumboCoverageCell(Vector(zero)) == -1, "zero vector has no cell", "coverage");
    Check(tally, RumboCoverageCell(Vector(nan)) == -1, "NaN vector has no cell", "coverage");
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
    Check(tally, RumboCoverageOccupiedCells(&coverage) == expected, "occupied cells", "coverage");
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
    Check(tally, memcmp(&batched, &coverage, sizeof(coverage)) == 0, "batch marks the same cells", "coverage");
    const float mixed[3][RUMBO_COVERAGE_BATCH_SIZE] = {{0.0f, NAN, 1.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}};
    RumboCoverageInitialise(&batched);
    RumboCoverageAddBatch(&batched, mixed[0], mixed[1], mixed[2], centre, 3);
    Check(tally, RumboCoverageOccupiedCells(&batched) == 1, "batch ignores zero and NaN directions", "coverage");
}

/**
 * @brief Solve and the coverage include the samples still in the calibrator's buffer: the
 * fit does not depend on the order of the samples, so a rotated order (other samples in
 * the buffer) must give the same calibration up to rounding, and the same cells as
 * RumboCoverageAdd. With 20 … 31 samples, leaving out the buffered ones (up to 11) would
 * move the offset by far more than the 1e-3 of the field allowed here for float rounding.
 */
static void TestOnlineBuffer(Tally *const tally) {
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
        Check(tally, RumboOnlineCalibratorSolve(&calibrator, 1.0f, &calibration) == RumboResultOk, "Solve", "10 or 11 samples");
        for (int i = 0; i < 3; i++) {
            Check(tally, fabsf(calibration.hardIronOffset[i] - centre[i]) <= 1e-3f, "offset", "10 or 11 samples");
            for (int j = 0; j < 3; j++) {
                Check(tally, fabsf(calibration.softIronMatrix[i][j] - ((i == j) ? 1.0f : 0.0f)) <= 1e-3f, "soft iron", "10 or 11 samples");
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
        Check(tally, RumboOnlineCalibratorSolve(&inOrder, vector->fieldStrength, &first) == RumboResultOk, "Solve", "buffered samples");
        Check(tally, RumboOnlineCalibratorSolve(&rotated, vector->fieldStrength, &second) == RumboResultOk, "Solve (rotated order)", "buffered samples");
        for (int axis = 0; axis < 3; axis++) {
            Check(tally, fabsf(first.hardIronOffset[axis] - second.hardIronOffset[axis]) <= 1e-3f * vector->fieldMagnitude, "order-independent offset", "buffered samples");
        }
        const float expected = RumboCoverageFraction(&coverage);
        Check(tally, RumboOnlineCalibratorCoverageFraction(&inOrder) == expected, "coverage with the buffer", "buffered samples");
        Check(tally, RumboOnlineCalibratorCoverageFraction(&rotated) == expected, "coverage with the buffer (rotated order)", "buffered samples");
    }
}

static void TestOnline(Tally *const tally) {
    Check(tally, sizeof(RumboOnlineCalibrator) < 512, "state under 512 bytes", "online");
    for (int index = 0; index < COUNT(onlineVectors); index++) {
        const OnlineVector *const vector = &onlineVectors[index];
        RumboOnlineCalibrator calibrator;
        RumboOnlineCalibratorInitialise(&calibrator, Vector(vector->coverageCentre));
        int rejected = 0;
        for (int sample = 0; sample < vector->numberOfSamples; sample++) {
            const RumboVector raw = Vector(vector->samples[sample]);
            const RumboResult added = RumboOnlineCalibratorAddSample(&calibrator, raw);
            Check(tally, added == (RumboVectorIsFinite(raw) ? RumboResultOk : RumboResultNonFiniteInput), "AddSample result", vector->name);
            rejected += (added != RumboResultOk);
        }
        Check(tally, RumboOnlineCalibratorSampleCount(&calibrator) == (uint32_t) (vector->numberOfSamples - rejected), "sample count", vector->name);
        RumboCalibration calibration;
        calibration.hardIronOffset[0] = SENTINEL;
        const RumboResult result = RumboOnlineCalibratorSolve(&calibrator, vector->fieldStrength, &calibration);
        Check(tally, result == vector->result, "Solve result", vector->name);
        if (result != RumboResultOk) {
            Check(tally, calibration.hardIronOffset[0] == SENTINEL, "Solve output untouched", vector->name);
            continue;
        }
        float largest = 0.0f;
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) {
                largest = fmaxf(largest, fabsf(vector->softIronMatrix[i][j]));
            }
        }
        for (int i = 0; i < 3; i++) {
            const float offsetError = fabsf(calibration.hardIronOffset[i] - vector->hardIronOffset[i]) / (ONLINE_OFFSET_TOLERANCE * vector->fieldMagnitude);
            tally->worstOffset = fmaxf(tally->worstOffset, offsetError);
            Check(tally, offsetError <= 1.0f, "offset", vector->name);
            for (int j = 0; j < 3; j++) {
                const float matrixError = fabsf(calibration.softIronMatrix[i][j] - vector->softIronMatrix[i][j]) / (ONLINE_MATRIX_TOLERANCE * largest);
                tally->worstMatrix = fmaxf(tally->worstMatrix, matrixError);
                Check(tally, matrixError <= 1.0f, "soft iron", vector->name);
            }
        }
        const int cells = (int) lroundf(RumboOnlineCalibratorCoverageFraction(&calibrator) * (float) RUMBO_COVERAGE_NUMBER_OF_CELLS);
        Check(tally, abs(cells - vector->coverageCells) <= ONLINE_COVERAGE_CELLS_TOLERANCE, "coverage cells", vector->name);
        RumboCalibration again;
        Check(tally, RumboOnlineCalibratorSolve(&calibrator, vector->fieldStrength, &again) == RumboResultOk &&
                         memcmp(&again, &calibration, sizeof(again)) == 0,
              "Solve leaves the state unchanged", vector->name);
        Check(tally, RumboOnlineCalibratorSolve(&calibrator, -1.0f, &again) == RumboResultInvalidFieldStrength, "negative field strength", vector->name);
        Check(tally, RumboOnlineCalibratorSolve(&calibrator, NAN, &again) == RumboResultInvalidFieldStrength, "NaN field strength", vector->name);
    }
}

static void TestResultStrings(Tally *const tally) {
    for (int result = RumboResultOk; result <= RumboResultInvalidFieldStrength; result++) {
        Check(tally, strcmp(RumboResultToString((RumboResult) result), "unknown result") != 0, "every result has a message", "RumboResultToString");
    }
}

int main(void) {
    Tally tally = {0, 0, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    TestApply(&tally);
    TestHeading(&tally);
    TestTriad(&tally);
    TestCoverage(&tally);
    TestOnline(&tally);
    TestOnlineBuffer(&tally);
    TestResultStrings(&tally);
    printf("RumboTests: %d checks, %d failures (%d apply, %d heading, %d TRIAD, %d coverage, %d online vectors)\n", tally.checks, tally.failures,
           COUNT(applyVectors), COUNT(headingVectors), COUNT(triadVectors), COUNT(coverageVectors), COUNT(onlineVectors));
    printf("RumboTests: largest error / tolerance: apply %.3f, heading %.3f, TRIAD %.3f, online offset %.3f, online soft iron %.3f\n",
           (double) tally.worstApply, (double) tally.worstHeading, (double) tally.worstTriad, (double) tally.worstOffset, (double) tally.worstMatrix);
    return (tally.failures == 0) ? 0 : 1;
}

//------------------------------------------------------------------------------
// End of file
