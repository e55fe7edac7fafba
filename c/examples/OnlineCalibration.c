/**
 * @file OnlineCalibration.c
 * @brief Example: calibrate a magnetometer on board. Reads raw samples "x y z" (one per
 * line, whitespace or comma separated) from standard input, feeds them to the online
 * calibrator and prints the calibration and the coverage.
 *
 * Usage: OnlineCalibration [fieldStrength [li-griffiths]] < samples.txt
 * (adjusted least squares, Python's default estimator, unless li-griffiths is given).
 */

//------------------------------------------------------------------------------
// Includes

#include "../Rumbo/Rumbo.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

//------------------------------------------------------------------------------
// Functions

int main(int argc, char *argv[]) {
    const float fieldStrength = (argc > 1) ? strtof(argv[1], NULL) : 1.0f;
    const RumboVector coverageCentre = {.axis = {.x = 0.0f, .y = 0.0f, .z = 0.0f}};
    RumboOnlineCalibrator calibrator;
    RumboOnlineCalibratorInitialise(&calibrator, coverageCentre);
    RumboVector sample;
    unsigned long rejected = 0;
    while (scanf(" %f%*[ ,\t] %f%*[ ,\t] %f", &sample.axis.x, &sample.axis.y, &sample.axis.z) == 3) {
        if (RumboOnlineCalibratorAddSample(&calibrator, sample) != RumboResultOk) {
            rejected++;
        }
    }
    RumboCalibration calibration;
    const int liGriffiths = (argc > 2) && (strcmp(argv[2], "li-griffiths") == 0);
    const RumboResult result = liGriffiths ? RumboOnlineCalibratorSolveLiGriffiths(&calibrator, fieldStrength, &calibration)
                                           : RumboOnlineCalibratorSolve(&calibrator, fieldStrength, &calibration);
    if (result != RumboResultOk) {
        fprintf(stderr, "OnlineCalibration: error: %s\n", RumboResultToString(result));
        return 2;
    }
    printf("{\"samples\": %lu, \"rejected\": %lu, \"coverage_fraction\": %.2f,\n", (unsigned long) RumboOnlineCalibratorSampleCount(&calibrator), rejected,
           (double) RumboOnlineCalibratorCoverageFraction(&calibrator));
    printf(" \"hard_iron_offset\": [%.9g, %.9g, %.9g],\n", (double) calibration.hardIronOffset[0], (double) calibration.hardIronOffset[1],
           (double) calibration.hardIronOffset[2]);
    printf(" \"soft_iron_matrix\": [");
    for (int row = 0; row < 3; row++) {
        printf("%s[%.9g, %.9g, %.9g]", (row > 0) ? ", " : "", (double) calibration.softIronMatrix[row][0], (double) calibration.softIronMatrix[row][1],
               (double) calibration.softIronMatrix[row][2]);
    }
    printf("]}\n");
    return 0;
}

//------------------------------------------------------------------------------
// End of file
