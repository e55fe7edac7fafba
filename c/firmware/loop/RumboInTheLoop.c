/**
 * @file RumboInTheLoop.c
 * @brief The firmware in the loop on a Cortex-M (qemu): what RumboInTheLoop.ino does on
 * the seed's ATmega328P, in C on c/firmware's platform functions (semihosting for the
 * text, the instruction counter for the time). Reads the same recorded sweep
 * (RumboLoopSamples.h), prints the same Mongoose lines
 *
 *     !ANG:,roll,pitch,yaw,SEN:,ax,ay,az,gx,gy,gz,mx,my,mz,heading,temperature,pressure,RAW:,ax,ay,az,gx,gy,gz,mx,my,mz
 *
 * feeds the online calibrator, solves once the coverage passes 0.65 and at the end, prints
 * "#RUMBO CALIBRATION" (sample count, b and K as IEEE-754 single hex) and "#RUMBO LOOP"
 * (instructions of AddSample + apply + heading and of the whole loop, printing included),
 * then "RUMBO DONE". No pacing: qemu's clock is instructions, and the counts say the share
 * of a CPU at 50 Hz.
 */

//------------------------------------------------------------------------------
// Includes

#include "../RumboPlatform.h"
#include "Rumbo.h"
#include "RumboLoopSamples.h"
#include <string.h>

//------------------------------------------------------------------------------
// Definitions

#define DEGREES_PER_RADIAN (57.2957795f)

//------------------------------------------------------------------------------
// Function declarations

static void WriteUnsigned(const uint32_t value, const int base);
static void WriteFixed(const float value, const int digits);
static void WriteHex(const float value);
static void WriteWords(const float *const values, const int count, const int digits);
static void Solve(RumboOnlineCalibrator *const calibrator, RumboCalibration *const calibration);

//------------------------------------------------------------------------------
// Functions

static void WriteUnsigned(const uint32_t value, const int base) {
    char text[12];
    int index = 11;
    uint32_t rest = value;
    text[index] = '\0';
    do {
        const uint32_t digit = rest % (uint32_t) base;
        text[--index] = (char) ((digit < 10u) ? ('0' + digit) : ('A' + digit - 10u));
        rest /= (uint32_t) base;
    } while (rest != 0u);
    RumboPlatformWrite(&text[index]);
}

/**
 * @brief A float with a fixed number of decimals (as Arduino's Print::print(float, digits)).
 */
static void WriteFixed(const float value, const int digits) {
    float magnitude = value;
    if (magnitude < 0.0f) {
        RumboPlatformWrite("-");
        magnitude = -magnitude;
    }
    float rounding = 0.5f;
    for (int digit = 0; digit < digits; digit++) {
        rounding /= 10.0f;
    }
    magnitude += rounding;
    const uint32_t whole = (uint32_t) magnitude;
    WriteUnsigned(whole, 10);
    if (digits > 0) {
        RumboPlatformWrite(".");
        float fraction = magnitude - (float) whole;
        for (int digit = 0; digit < digits; digit++) {
            fraction *= 10.0f;
            const uint32_t figure = (uint32_t) fraction;
            WriteUnsigned(figure, 10);
            fraction -= (float) figure;
        }
    }
}

static void WriteHex(const float value) {
    uint32_t bits;
    memcpy(&bits, &value, sizeof(bits));
    RumboPlatformWrite(" ");
    WriteUnsigned(bits, 16);
}

static void WriteWords(const float *const values, const int count, const int digits) {
    for (int index = 0; index < count; index++) {
        RumboPlatformWrite(",");
        WriteFixed(values[index], digits);
    }
}

static void Solve(RumboOnlineCalibrator *const calibrator, RumboCalibration *const calibration) {
    RumboCalibration fitted;
    const RumboResult result = RumboOnlineCalibratorSolve(calibrator, 1.0f, &fitted);
    if (result != RumboResultOk) {
        RumboPlatformWrite("#RUMBO SOLVE FAILED ");
        RumboPlatformWrite(RumboResultToString(result));
        RumboPlatformWrite("\n");
        return;
    }
    *calibration = fitted;
    RumboPlatformWrite("#RUMBO CALIBRATION ");
    WriteUnsigned(RumboOnlineCalibratorSampleCount(calibrator), 10);
    for (int i = 0; i < 3; i++) {
        WriteHex(calibration->hardIronOffset[i]);
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            WriteHex(calibration->softIronMatrix[i][j]);
        }
    }
    RumboPlatformWrite("\n");
}

int main(void) {
    RumboPlatformInitialise();
    static RumboOnlineCalibrator calibrator;
    RumboCalibration calibration = {{0.0f, 0.0f, 0.0f}, {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}}};
    const RumboVector zero = {.axis = {.x = 0.0f, .y = 0.0f, .z = 0.0f}};
    RumboOnlineCalibratorInitialise(&calibrator, zero);
    int solvedOnce = 0;
    uint32_t calibratorInstructions = 0;
    uint32_t loopInstructions = 0;
    for (unsigned int index = 0; index < RUMBO_LOOP_SAMPLES; index++) {
        const uint32_t start = RumboPlatformCycles();
        const int16_t *const words = rumboLoopSamples[index];
        const RumboVector raw = {.axis = {.x = (float) words[0], .y = (float) words[1], .z = (float) words[2]}};
        const RumboVector accelerometer = {.axis = {.x = (float) words[3], .y = (float) words[4], .z = (float) words[5]}};
        (void) RumboOnlineCalibratorAddSample(&calibrator, raw);
        RumboVector calibrated = {.axis = {.x = 0.0f, .y = 0.0f, .z = 0.0f}};
        float heading = 0.0f;
        (void) RumboCalibrationApply(&calibration, raw, &calibrated);
        (void) RumboHeadingTiltCompensated(accelerometer, calibrated, RumboFrameNed, &heading);
        calibratorInstructions += RumboPlatformCycles() - start;

        const float ay = accelerometer.axis.y, az = accelerometer.axis.z;
        const float angles[3] = {atan2f(-ay, -az) * DEGREES_PER_RADIAN, atan2f(accelerometer.axis.x, sqrtf(ay * ay + az * az)) * DEGREES_PER_RADIAN, heading};
        const float sensors[12] = {-accelerometer.axis.x, -ay, -az, 0.0f, 0.0f, 0.0f, raw.axis.x - calibration.hardIronOffset[0], raw.axis.y - calibration.hardIronOffset[1],
                                   raw.axis.z - calibration.hardIronOffset[2], heading / DEGREES_PER_RADIAN, 0.0f, 0.0f};
        RumboPlatformWrite("!ANG:");
        WriteWords(angles, 3, 2);
        RumboPlatformWrite(",SEN:");
        WriteWords(sensors, 9, 2);
        WriteWords(&sensors[9], 1, 4);
        WriteWords(&sensors[10], 2, 0);
        RumboPlatformWrite(",RAW:");
        const float registers[9] = {(float) words[3], (float) words[4], (float) words[5], 0.0f, 0.0f, 0.0f, (float) words[0], (float) words[1], (float) words[2]};
        WriteWords(registers, 9, 0);
        RumboPlatformWrite("\n");
        if ((solvedOnce == 0) && (RumboOnlineCalibratorCoverageFraction(&calibrator) > 0.65f)) {
            Solve(&calibrator, &calibration);
            solvedOnce = 1;
        }
        loopInstructions += RumboPlatformCycles() - start;
    }
    const uint32_t start = RumboPlatformCycles();
    Solve(&calibrator, &calibration);
    const uint32_t solveInstructions = RumboPlatformCycles() - start;
    RumboPlatformWrite("#RUMBO LOOP samples ");
    WriteUnsigned(RUMBO_LOOP_SAMPLES, 10);
    RumboPlatformWrite(" calibrator_instructions ");
    WriteUnsigned(calibratorInstructions, 10);
    RumboPlatformWrite(" loop_instructions ");
    WriteUnsigned(loopInstructions, 10);
    RumboPlatformWrite(" solve_instructions ");
    WriteUnsigned(solveInstructions, 10);
    RumboPlatformWrite("\nRUMBO DONE\n");
    RumboPlatformExit(0);
    return 0;
}

//------------------------------------------------------------------------------
// End of file
