/**
 * @file RumboCoverage.h
 * @brief Which of the 100 equal-area cells of the sphere of directions hold a sample: the
 * port of rumbo.assess.coverage.SphereCells(100), one bit per cell.
 */

#ifndef RUMBO_COVERAGE_H
#define RUMBO_COVERAGE_H

//------------------------------------------------------------------------------
// Includes

#include "RumboMath.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Cells of the partition (rumbo.assess.coverage.DEFAULT_CELLS): about 20° across each.
 */
#define RUMBO_COVERAGE_NUMBER_OF_CELLS (100)

/**
 * @brief 32-bit words of the occupancy bit set.
 */
#define RUMBO_COVERAGE_NUMBER_OF_WORDS ((RUMBO_COVERAGE_NUMBER_OF_CELLS + 31) / 32)

/**
 * @brief Directions handled together by RumboCoverageAddBatch.
 */
#define RUMBO_COVERAGE_BATCH_SIZE (12)

/**
 * @brief Occupancy of the cells (bit i of word i / 32 set: cell i holds a sample).
 */
typedef struct {
    uint32_t occupied[RUMBO_COVERAGE_NUMBER_OF_WORDS];
} RumboCoverage;

//------------------------------------------------------------------------------
// Function declarations

#ifdef __cplusplus
extern "C" {
#endif

void RumboCoverageInitialise(RumboCoverage *const coverage);

int RumboCoverageCell(const RumboVector direction);

void RumboCoverageAdd(RumboCoverage *const coverage, const RumboVector direction);

void RumboCoverageAddBatch(RumboCoverage *const coverage, const float x[RUMBO_COVERAGE_BATCH_SIZE], const float y[RUMBO_COVERAGE_BATCH_SIZE],
                           const float z[RUMBO_COVERAGE_BATCH_SIZE], const float centre[3], const int count);

int RumboCoverageOccupiedCells(const RumboCoverage *const coverage);

float RumboCoverageFraction(const RumboCoverage *const coverage);

#ifdef __cplusplus
}
#endif

#endif

//------------------------------------------------------------------------------
// End of file
