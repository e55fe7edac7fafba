/**
 * @file RumboFirmwareTests.c
 * @brief The shared test vectors on a microcontroller: reads them as a binary stream
 * (written from the files in vectors/ by c/firmware/firmware.py; no JSON on the target), checks
 * each one with c/tests/RumboVectorChecks.c, times every library call of the Ok vectors
 * with the platform's counter and prints integer-only lines "RUMBO ..." for the driver.
 *
 * Stream: records of a tag byte and little-endian fields. 'T' tolerances; 'A' apply,
 * 'H' heading, 'Q' TRIAD, 'C' coverage cell, 'O' online vector followed by its samples;
 * 'E' end. Names are a length byte and that many characters.
 */

//------------------------------------------------------------------------------
// Includes

#include "../tests/RumboVectorChecks.h"
#include "RumboPlatform.h"
#include <string.h>

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Whether this image holds the online calibrator's checks (0 on an ATmega328P,
 * where it does not fit: see docs/c-library.md).
 */
#ifndef RUMBO_FIRMWARE_ONLINE
#define RUMBO_FIRMWARE_ONLINE (1)
#endif

/**
 * @brief Whether this image holds the checks of apply, heading, TRIAD and coverage (0 in
 * the ATmega328P's online image: the runner with every check is more than its 32 KB of
 * flash, so it runs two images).
 */
#ifndef RUMBO_FIRMWARE_BASIC
#define RUMBO_FIRMWARE_BASIC (1)
#endif

//------------------------------------------------------------------------------
// Function declarations

static void WriteNumber(const uint32_t value);
static void Fail(void *const context, const char *const what, const char *const name);
static int ReadFloats(float *const values, const int count);
static int ReadResult(RumboResult *const result);
static int ReadInteger(int *const value);
static int ReadName(char name[RUMBO_CHECK_NAME_LENGTH]);
#if RUMBO_FIRMWARE_ONLINE
static int ReadSample(void *const source, float sample[3]);
#endif
static int RunRecord(RumboChecks *const checks, const uint8_t tag);
static void Report(const RumboChecks *const checks);

//------------------------------------------------------------------------------
// Functions

static void WriteNumber(const uint32_t value) {
    char text[11];
    int index = 10;
    uint32_t rest = value;
    text[index] = '\0';
    do {
        text[--index] = (char) ('0' + (rest % 10u));
        rest /= 10u;
    } while (rest != 0u);
    RumboPlatformWrite(&text[index]);
}

static void Fail(void *const context, const char *const what, const char *const name) {
    (void) context;
    RumboPlatformWrite("RUMBO FAIL ");
    RumboPlatformWrite(what);
    RumboPlatformWrite(" [");
    RumboPlatformWrite(name);
    RumboPlatformWrite("]\n");
}

static int ReadFloats(float *const values, const int count) {
    return RumboPlatformRead(values, (size_t) count * sizeof(float)); // IEEE 754 single, little-endian on every target
}

static int ReadResult(RumboResult *const result) {
    uint8_t code;
    if (RumboPlatformRead(&code, 1) == 0) {
        return 0;
    }
    *result = (RumboResult) code;
    return 1;
}

static int ReadInteger(int *const value) {
    uint8_t bytes[4];
    if (RumboPlatformRead(bytes, 4) == 0) {
        return 0;
    }
    const uint32_t word = (uint32_t) bytes[0] | ((uint32_t) bytes[1] << 8) | ((uint32_t) bytes[2] << 16) | ((uint32_t) bytes[3] << 24);
    *value = (int) (int32_t) word;
    return 1;
}

static int ReadName(char name[RUMBO_CHECK_NAME_LENGTH]) {
    uint8_t length;
    if ((RumboPlatformRead(&length, 1) == 0) || (length >= RUMBO_CHECK_NAME_LENGTH) || (RumboPlatformRead(name, length) == 0)) {
        return 0;
    }
    name[length] = '\0';
    return 1;
}

#if RUMBO_FIRMWARE_ONLINE
static int ReadSample(void *const source, float sample[3]) {
    (void) source;
    return ReadFloats(sample, 3);
}
#endif

/**
 * @brief Reads and checks one record. Returns 0 at the end or on a damaged stream.
 */
static int RunRecord(RumboChecks *const checks, const uint8_t tag) {
    switch (tag) {
#if RUMBO_FIRMWARE_BASIC
        case 'A': {
            RumboApplyCase vector;
            return ReadName(vector.name) && ReadFloats(vector.hardIronOffset, 3) && ReadFloats(&vector.softIronMatrix[0][0], 9) && ReadFloats(vector.raw, 3) &&
                   ReadResult(&vector.result) && ReadFloats(vector.calibrated, 3) && (RumboChecksApply(checks, &vector), 1);
        }
        case 'H': {
            RumboHeadingCase vector;
            return ReadName(vector.name) && ReadFloats(vector.accelerometer, 3) && ReadFloats(vector.magnetometer, 3) && ReadFloats(&vector.declinationDegrees, 1) &&
                   ReadResult(&vector.result) && ReadFloats(&vector.headingDegrees, 1) && (RumboChecksHeading(checks, &vector), 1);
        }
        case 'Q': {
            RumboTriadCase vector;
            return ReadName(vector.name) && ReadFloats(vector.accelerometer, 3) && ReadFloats(vector.magnetometer, 3) && ReadResult(&vector.result) &&
                   ReadFloats(vector.quaternion, 4) && (RumboChecksTriad(checks, &vector), 1);
        }
        case 'C': {
            RumboCoverageCase vector;
            return ReadFloats(vector.direction, 3) && ReadInteger(&vector.cell) && (RumboChecksCoverage(checks, &vector), 1);
        }
#endif
#if RUMBO_FIRMWARE_ONLINE
        case 'O': {
            RumboOnlineCase vector;
            return ReadName(vector.name) && ReadInteger(&vector.numberOfSamples) && ReadFloats(&vector.fieldStrength, 1) && ReadFloats(vector.coverageCentre, 3) &&
                   ReadResult(&vector.result) && ReadFloats(vector.hardIronOffset, 3) && ReadFloats(&vector.softIronMatrix[0][0], 9) &&
                   ReadFloats(&vector.fieldMagnitude, 1) && ReadInteger(&vector.coverageCells) && (RumboChecksOnline(checks, &vector, ReadSample, NULL), 1);
        }
#endif
        default:
            return 0;
    }
}

/**
 * @brief Prints the tally: vectors passed per kind, largest error / tolerance (in
 * millionths), the timed calls (count, total, longest) and the totals.
 */
static void Report(const RumboChecks *const checks) {
    static const char *const kinds[RumboCheckNumberOfKinds] = {"apply", "heading", "triad", "coverage", "online"};
    static const char *const errors[RumboCheckNumberOfErrors] = {"apply", "heading", "triad", "online_offset", "online_matrix"};
    static const char *const timed[RumboCheckNumberOfTimed] = {"RumboCalibrationApply", "RumboHeadingTiltCompensated", "RumboAttitudeTriad",
                                                               "RumboOnlineCalibratorAddSample", "RumboOnlineCalibratorSolve"};
    for (int kind = 0; kind < RumboCheckNumberOfKinds; kind++) {
        RumboPlatformWrite("RUMBO VECTORS ");
        RumboPlatformWrite(kinds[kind]);
        RumboPlatformWrite(" ");
        WriteNumber((uint32_t) checks->vectorsPassed[kind]);
        RumboPlatformWrite(" ");
        WriteNumber((uint32_t) checks->vectors[kind]);
        RumboPlatformWrite("\n");
    }
    for (int error = 0; error < RumboCheckNumberOfErrors; error++) {
        RumboPlatformWrite("RUMBO WORST ");
        RumboPlatformWrite(errors[error]);
        RumboPlatformWrite(" ");
        WriteNumber((uint32_t) (checks->worst[error] * 1e6f + 0.5f));
        RumboPlatformWrite("\n");
    }
    for (int call = 0; call < RumboCheckNumberOfTimed; call++) {
        RumboPlatformWrite("RUMBO TIMING ");
        RumboPlatformWrite(timed[call]);
        RumboPlatformWrite(" ");
        WriteNumber(checks->timing[call].calls);
        RumboPlatformWrite(" ");
        WriteNumber(checks->timing[call].total);
        RumboPlatformWrite(" ");
        WriteNumber(checks->timing[call].longest);
        RumboPlatformWrite("\n");
    }
    RumboPlatformWrite("RUMBO DONE ");
    WriteNumber((uint32_t) checks->checks);
    RumboPlatformWrite(" ");
    WriteNumber((uint32_t) checks->failures);
    RumboPlatformWrite("\n");
}

int main(void) {
    RumboPlatformInitialise();
    uint8_t tag = 0;
    float values[5];
    int cells;
    if ((RumboPlatformRead(&tag, 1) == 0) || (tag != 'T') || (ReadFloats(values, 5) == 0) || (ReadInteger(&cells) == 0)) {
        RumboPlatformWrite("RUMBO ERROR no tolerances at the start of the stream\n");
        RumboPlatformExit(2);
    }
    const RumboCheckTolerances tolerances = {values[0], values[1], values[2], values[3], values[4], cells};
    RumboChecks checks;
    RumboChecksInitialise(&checks, tolerances, Fail, RumboPlatformCycles, NULL);
    while ((RumboPlatformRead(&tag, 1) != 0) && (tag != 'E')) {
        if (RunRecord(&checks, tag) == 0) {
            RumboPlatformWrite("RUMBO ERROR damaged stream or a record this image does not hold\n");
            RumboPlatformExit(2);
        }
    }
    Report(&checks);
    RumboPlatformExit((checks.failures == 0) ? 0 : 1);
    return 0;
}

//------------------------------------------------------------------------------
// End of file
