/**
 * @file Heading.c
 * @brief Example: calibrate one magnetometer sample and compute the tilt-compensated
 * true heading and the TRIAD attitude, as a flight controller does every sample.
 */

//------------------------------------------------------------------------------
// Includes

#include "../Rumbo/Rumbo.h"
#include <stdio.h>

//------------------------------------------------------------------------------
// Functions

int main(void) {
    // A calibration as `rumbo export CAL.json --format c-header` writes it (raw counts in, µT out).
    const RumboCalibration calibration = {
        .hardIronOffset = {181.5f, -118.2f, -64.0f},
        .softIronMatrix = {{0.1042f, 0.0011f, -0.0007f}, {0.0011f, 0.0987f, 0.0004f}, {-0.0007f, 0.0004f, 0.1013f}},
    };
    const float declinationDegrees = -9.74f; // Montevideo, 2012: 9.74° west

    const RumboVector accelerometer = {.axis = {.x = 0.17f, .y = -0.05f, .z = -9.79f}}; // m/s², body FRD
    const RumboVector magnetometer = {.axis = {.x = 340.0f, .y = -101.0f, .z = -190.0f}}; // raw counts

    RumboVector calibrated;
    RumboResult result = RumboCalibrationApply(&calibration, magnetometer, &calibrated);
    if (result != RumboResultOk) {
        printf("apply: %s\n", RumboResultToString(result));
        return 1;
    }
    float magneticHeading;
    result = RumboHeadingTiltCompensated(accelerometer, calibrated, RumboFrameNed, &magneticHeading);
    if (result != RumboResultOk) {
        printf("heading: %s\n", RumboResultToString(result)); // keep the last good heading
        return 1;
    }
    float trueHeading;
    (void) RumboHeadingTrue(magneticHeading, declinationDegrees, &trueHeading);
    RumboQuaternion attitude;
    result = RumboAttitudeTriad(accelerometer, calibrated, RumboFrameNed, &attitude);
    if (result != RumboResultOk) {
        printf("TRIAD: %s\n", RumboResultToString(result));
        return 1;
    }
    printf("calibrated field: %.2f %.2f %.2f\n", (double) calibrated.axis.x, (double) calibrated.axis.y, (double) calibrated.axis.z);
    printf("magnetic heading: %.2f deg, true heading: %.2f deg\n", (double) magneticHeading, (double) trueHeading);
    printf("attitude (w, x, y, z): %.4f %.4f %.4f %.4f\n", (double) attitude.element.w, (double) attitude.element.x, (double) attitude.element.y,
           (double) attitude.element.z);
    return 0;
}

//------------------------------------------------------------------------------
// End of file
