/**
 * @file c_cost.c
 * @brief Workload for benchmarks/c_cost.py: valgrind's callgrind counts the instructions
 * inside each Bench* function (--toggle-collect), which the script divides by the samples.
 */

//------------------------------------------------------------------------------
// Includes

#include "../c/Rumbo/Rumbo.h"
#include <stdio.h>
#include <stdlib.h>

//------------------------------------------------------------------------------
// Definitions

#define TABLE (1024)

//------------------------------------------------------------------------------
// Functions

__attribute__((noinline)) float BenchApplyHeading(const RumboCalibration *const calibration, const RumboVector *const accelerometer,
                                                  const RumboVector *const magnetometer, const int samples) {
    float sum = 0.0f;
    for (int i = 0; i < samples; i++) {
        RumboVector calibrated;
        float heading;
        if ((RumboCalibrationApply(calibration, magnetometer[i % TABLE], &calibrated) == RumboResultOk) &&
            (RumboHeadingTiltCompensated(accelerometer[i % TABLE], calibrated, RumboFrameNed, &heading) == RumboResultOk)) {
            sum += heading;
        }
    }
    return sum;
}

__attribute__((noinline)) float BenchTriad(const RumboVector *const accelerometer, const RumboVector *const magnetometer, const int samples) {
    float sum = 0.0f;
    for (int i = 0; i < samples; i++) {
        RumboQuaternion quaternion;
        if (RumboAttitudeTriad(accelerometer[i % TABLE], magnetometer[i % TABLE], RumboFrameNed, &quaternion) == RumboResultOk) {
            sum += quaternion.element.w;
        }
    }
    return sum;
}

__attribute__((noinline)) void BenchAddSample(RumboOnlineCalibrator *const calibrator, const RumboVector *const magnetometer, const int samples) {
    for (int i = 0; i < samples; i++) {
        (void) RumboOnlineCalibratorAddSample(calibrator, magnetometer[i % TABLE]);
    }
}

__attribute__((noinline)) RumboResult BenchSolve(const RumboOnlineCalibrator *const calibrator, RumboCalibration *const calibration) {
    return RumboOnlineCalibratorSolve(calibrator, 1.0f, calibration);
}

int main(int argc, char *argv[]) {
    const int samples = (argc > 1) ? atoi(argv[1]) : 100000;
    static RumboVector accelerometer[TABLE];
    static RumboVector magnetometer[TABLE];
    unsigned int seed = 12345u;
    for (int i = 0; i < TABLE; i++) { // attitudes spread over the sphere, field 50 µT dipping 40°
        seed = seed * 1103515245u + 12345u;
        const float yaw = (float) (seed % 3600u) * (RUMBO_PI / 1800.0f);
        seed = seed * 1103515245u + 12345u;
        const float pitch = ((float) (seed % 1600u) - 800.0f) * (RUMBO_PI / 1800.0f);
        const float cy = cosf(yaw), sy = sinf(yaw), cp = cosf(pitch), sp = sinf(pitch);
        accelerometer[i].axis.x = 9.81f * sp;
        accelerometer[i].axis.y = 0.0f;
        accelerometer[i].axis.z = -9.81f * cp;
        const float north = 38.3f, down = 32.1f;
        const RumboVector field = {.axis = {.x = cp * cy * north - sp * down, .y = -sy * north, .z = sp * cy * north + cp * down}};
        magnetometer[i].axis.x = 1.1f * field.axis.x + 120.0f;
        magnetometer[i].axis.y = 0.9f * field.axis.y - 40.0f;
        magnetometer[i].axis.z = field.axis.z + 15.0f;
    }
    const RumboCalibration calibration = {.hardIronOffset = {120.0f, -40.0f, 15.0f}, .softIronMatrix = {{0.909f, 0.0f, 0.0f}, {0.0f, 1.111f, 0.0f}, {0.0f, 0.0f, 1.0f}}};
    const float sum = BenchApplyHeading(&calibration, accelerometer, magnetometer, samples) + BenchTriad(accelerometer, magnetometer, samples);
    RumboOnlineCalibrator calibrator;
    const RumboVector zero = {.axis = {.x = 0.0f, .y = 0.0f, .z = 0.0f}};
    RumboOnlineCalibratorInitialise(&calibrator, zero);
    BenchAddSample(&calibrator, magnetometer, samples);
    RumboCalibration fitted;
    const RumboResult result = BenchSolve(&calibrator, &fitted);
    printf("state %u bytes\n", (unsigned) sizeof(RumboOnlineCalibrator));
    printf("%d samples, heading sum %.1f, solve %s, offset %.2f %.2f %.2f\n", samples, (double) sum, RumboResultToString(result),
           (double) fitted.hardIronOffset[0], (double) fitted.hardIronOffset[1], (double) fitted.hardIronOffset[2]);
    return result == RumboResultOk ? 0 : 1;
}

//------------------------------------------------------------------------------
// End of file
