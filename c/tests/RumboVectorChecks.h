/**
 * @file RumboVectorChecks.h
 * @brief The check of one shared test vector against the C library, the same on the
 * build machine (RumboTests.c) and on the microcontrollers (c/firmware): each platform
 * reads its vectors its own way, fills these cases and reports failures through a hook.
 */

#ifndef RUMBO_VECTOR_CHECKS_H
#define RUMBO_VECTOR_CHECKS_H

//------------------------------------------------------------------------------
// Includes

#include "../Rumbo/Rumbo.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Longest vector name kept (with its NUL).
 */
#define RUMBO_CHECK_NAME_LENGTH (64)

/**
 * @brief The kinds of vector, the errors compared with a tolerance, and the calls timed
 * while checking them.
 */
typedef enum {
    RumboCheckKindApply = 0,
    RumboCheckKindHeading,
    RumboCheckKindTriad,
    RumboCheckKindCoverage,
    RumboCheckKindOnline,
    RumboCheckNumberOfKinds,
} RumboCheckKind;

typedef enum {
    RumboCheckErrorApply = 0,
    RumboCheckErrorHeading,
    RumboCheckErrorTriad,
    RumboCheckErrorOnlineOffset,
    RumboCheckErrorOnlineMatrix,
    RumboCheckNumberOfErrors,
} RumboCheckError;

typedef enum {
    RumboCheckTimedApply = 0,
    RumboCheckTimedHeading,
    RumboCheckTimedTriad,
    RumboCheckTimedAddSample,
    RumboCheckTimedSolve,
    RumboCheckNumberOfTimed,
} RumboCheckTimed;

/**
 * @brief The tolerances the vector files state (their "tolerance" entries).
 */
typedef struct {
    float applyRelative;
    float headingDegrees;
    float triadAbsolute;
    float onlineOffsetRelativeToField;
    float onlineMatrixRelative;
    int onlineCoverageCells;
} RumboCheckTolerances;

typedef struct {
    char name[RUMBO_CHECK_NAME_LENGTH];
    float hardIronOffset[3];
    float softIronMatrix[3][3];
    float raw[3];
    RumboResult result;
    float calibrated[3];
} RumboApplyCase;

typedef struct {
    char name[RUMBO_CHECK_NAME_LENGTH];
    float accelerometer[3];
    float magnetometer[3];
    float declinationDegrees;
    RumboResult result;
    float headingDegrees;
} RumboHeadingCase;

typedef struct {
    char name[RUMBO_CHECK_NAME_LENGTH];
    float accelerometer[3];
    float magnetometer[3];
    RumboResult result;
    float quaternion[4];
} RumboTriadCase;

typedef struct {
    float direction[3];
    int cell;
} RumboCoverageCase;

/**
 * @brief An online vector without its samples, which the check reads one at a time.
 */
typedef struct {
    char name[RUMBO_CHECK_NAME_LENGTH];
    int numberOfSamples;
    float fieldStrength;
    float coverageCentre[3];
    RumboResult result;
    float hardIronOffset[3];
    float softIronMatrix[3][3];
    float fieldMagnitude;
    int coverageCells;
} RumboOnlineCase;

/**
 * @brief Gives the next sample of an online vector; returns 0 if there is none.
 */
typedef int (*RumboCheckSampleReader)(void *const source, float sample[3]);

/**
 * @brief Calls timed: how many, total and longest, in the platform clock's unit.
 */
typedef struct {
    uint32_t calls;
    uint32_t total;
    uint32_t longest;
} RumboCheckTiming;

/**
 * @brief The running tally. fail is called for each failed check (what, vector name);
 * clock, if not NULL, reads a free-running cycle or instruction counter, and each library
 * call of an Ok vector is timed with it (the cost of reading it taken off).
 */
typedef struct {
    RumboCheckTolerances tolerances;
    void (*fail)(void *const context, const char *const what, const char *const name);
    uint32_t (*clock)(void);
    void *context;
    uint32_t clockCost;
    int checks;
    int failures;
    int vectors[RumboCheckNumberOfKinds];
    int vectorsPassed[RumboCheckNumberOfKinds];
    float worst[RumboCheckNumberOfErrors]; // largest error / tolerance
    RumboCheckTiming timing[RumboCheckNumberOfTimed];
} RumboChecks;

//------------------------------------------------------------------------------
// Function declarations

void RumboChecksInitialise(RumboChecks *const checks, const RumboCheckTolerances tolerances, void (*const fail)(void *const context, const char *const what, const char *const name),
                           uint32_t (*const clock)(void), void *const context);

void RumboChecksCondition(RumboChecks *const checks, const int condition, const char *const what, const char *const name);

void RumboChecksApply(RumboChecks *const checks, const RumboApplyCase *const vector);

void RumboChecksHeading(RumboChecks *const checks, const RumboHeadingCase *const vector);

void RumboChecksTriad(RumboChecks *const checks, const RumboTriadCase *const vector);

void RumboChecksCoverage(RumboChecks *const checks, const RumboCoverageCase *const vector);

void RumboChecksOnline(RumboChecks *const checks, const RumboOnlineCase *const vector, const RumboCheckSampleReader read, void *const source);

#endif

//------------------------------------------------------------------------------
// End of file
