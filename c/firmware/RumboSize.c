/**
 * @file RumboSize.c
 * @brief Sizing images: the library parts a firmware links, called on inputs the
 * compiler cannot see (volatile), so that the linked size is what a firmware pays.
 * RUMBO_SIZE_PART 0: nothing (the start-up code alone, subtracted from the others);
 * 1: RumboCalibrationApply + RumboHeadingTiltCompensated; 2: the whole library;
 * 3: the online calibrator alone (Initialise, AddSample, Solve, CoverageFraction).
 */

//------------------------------------------------------------------------------
// Includes

#include "../Rumbo/Rumbo.h"

//------------------------------------------------------------------------------
// Variables

static volatile float input[6];
static volatile float output[4];

//------------------------------------------------------------------------------
// Functions

#if RUMBO_SIZE_PART >= 1
static RumboVector Input(const int first) {
    const RumboVector vector = {.axis = {.x = input[first], .y = input[first + 1], .z = input[first + 2]}};
    return vector;
}
#endif

int main(void) {
#if RUMBO_SIZE_PART == 3
    RumboOnlineCalibrator calibrator;
    RumboOnlineCalibratorInitialise(&calibrator, Input(0));
    for (int sample = 0; sample < (int) input[5]; sample++) {
        (void) RumboOnlineCalibratorAddSample(&calibrator, Input(sample % 4));
    }
    RumboCalibration fitted;
    if (RumboOnlineCalibratorSolve(&calibrator, input[2], &fitted) == RumboResultOk) {
        output[3] = fitted.hardIronOffset[0] + RumboOnlineCalibratorCoverageFraction(&calibrator) + (float) RumboOnlineCalibratorSampleCount(&calibrator);
    }
    return 0;
#endif
#if (RUMBO_SIZE_PART >= 1) && (RUMBO_SIZE_PART <= 2)
    const RumboCalibration calibration = {.hardIronOffset = {input[0], input[1], input[2]},
                                          .softIronMatrix = {{input[3], 0.0f, 0.0f}, {0.0f, input[4], 0.0f}, {0.0f, 0.0f, input[5]}}};
    RumboVector calibrated;
    float heading;
    if ((RumboCalibrationApply(&calibration, Input(0), &calibrated) == RumboResultOk) &&
        (RumboHeadingTiltCompensated(Input(3), calibrated, RumboFrameNed, &heading) == RumboResultOk)) {
        output[0] = heading;
    }
#endif
#if RUMBO_SIZE_PART == 2
    float trueHeading;
    if (RumboHeadingTrue(output[0], input[1], &trueHeading) == RumboResultOk) {
        output[1] = trueHeading;
    }
    RumboQuaternion quaternion;
    if (RumboAttitudeTriad(Input(0), Input(3), RumboFrameEnu, &quaternion) == RumboResultOk) {
        output[2] = quaternion.element.w;
    }
    RumboOnlineCalibrator calibrator;
    RumboOnlineCalibratorInitialise(&calibrator, Input(0));
    for (int sample = 0; sample < (int) input[5]; sample++) {
        (void) RumboOnlineCalibratorAddSample(&calibrator, Input(sample % 4));
    }
    RumboCalibration fitted;
    if (RumboOnlineCalibratorSolve(&calibrator, input[2], &fitted) == RumboResultOk) {
        output[3] = fitted.hardIronOffset[0] + RumboOnlineCalibratorCoverageFraction(&calibrator) + (float) RumboOnlineCalibratorSampleCount(&calibrator);
    }
    output[0] = (float) RumboResultToString(RumboResultOk)[0];
#endif
    return 0;
}

//------------------------------------------------------------------------------
// End of file
