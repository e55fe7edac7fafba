/**
 * @file RumboCoverage.c
 * @brief Which of the 100 equal-area cells of the sphere of directions hold a sample: the
 * port of rumbo.assess.coverage.SphereCells(100), one bit per cell.
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboCoverage.h"
#include "RumboFlash.h"
#include <float.h>

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Zones of the partition, north cap to south cap.
 */
#define NUMBER_OF_ZONES (10)

/**
 * @brief Edges of the zones as c·|c|, c = z / |direction| the cosine of the colatitude:
 * SphereCells(100).boundaries 0.98, 0.86, 0.64, 0.34, 0, -0.34, ... squared with their
 * sign. c·|c| is monotonic in c and needs no square root: dz·|dz| / |direction|².
 * A direction is in zone k when k of these edges are ≥ c·|c| (Python's searchsorted).
 */
static const float zoneEdgeSigned[NUMBER_OF_ZONES - 1] RUMBO_FLASH = {
    0.9604f, 0.7396f, 0.4096f, 0.1156f, 0.0f, -0.1156f, -0.4096f, -0.7396f, -0.9604f,
};

/**
 * @brief Cells in each zone (SphereCells(100).counts) as a quarter (sectors per unit of
 * diamond angle), index of each zone's first cell, and of its first edge in cellEdge.
 */
static const float zoneQuarterCells[NUMBER_OF_ZONES] RUMBO_FLASH = {0.25f, 1.5f, 2.75f, 3.75f, 4.25f, 4.25f, 3.75f, 2.75f, 1.5f, 0.25f};
static const unsigned char zoneFirstCell[NUMBER_OF_ZONES] RUMBO_FLASH = {0, 1, 7, 18, 33, 50, 67, 82, 93, 99};
static const unsigned char zoneFirstEdge[NUMBER_OF_ZONES] RUMBO_FLASH = {0, 3, 11, 24, 41, 60, 79, 96, 109, 117};

/**
 * @brief Edge value above every diamond angle (they are at most 4).
 */
#define PAST_THE_END (8.0f)

/**
 * @brief Start longitude of every cell, 2πk/n for sector k of a zone of n cells, as a
 * diamond angle in [0, 4]: quadrant q plus tan(φ)/(1 + tan(φ)) for the angle φ into the
 * quadrant, monotonic in longitude (one division instead of atan2f). Each zone's row
 * ends with two values above every angle, so that neither neighbour of an estimate
 * (0 … n) needs a bounds check.
 */
static const float cellEdge[RUMBO_COVERAGE_NUMBER_OF_CELLS + 2 * NUMBER_OF_ZONES] RUMBO_FLASH = {
        0.0f, PAST_THE_END, PAST_THE_END,
        0.0f, 0.633974596f, 1.3660254f, 2.0f, 2.6339746f, 3.3660254f, PAST_THE_END, PAST_THE_END,
        0.0f, 0.391231658f, 0.686490358f, 1.12570469f, 1.46423929f, 1.77302066f, 2.22697934f, 2.53576071f, 2.87429531f, 3.31350964f, 3.60876834f, PAST_THE_END, PAST_THE_END,
        0.0f, 0.308067982f, 0.52620389f, 0.754762725f, 1.09510798f, 1.3660254f, 1.57919222f, 1.8247038f, 2.1752962f, 2.42080778f, 2.6339746f, 2.90489202f, 3.24523728f, 3.47379611f, 3.69193202f, PAST_THE_END, PAST_THE_END,
        0.0f, 0.279228404f, 0.476883605f, 0.66758311f, 0.91519472f, 1.22150183f, 1.43025298f, 1.61759893f, 1.84250797f, 2.15749203f, 2.38240107f, 2.56974702f, 2.77849817f, 3.08480528f, 3.33241689f, 3.5231164f, 3.7207716f, PAST_THE_END, PAST_THE_END,
        0.0f, 0.279228404f, 0.476883605f, 0.66758311f, 0.91519472f, 1.22150183f, 1.43025298f, 1.61759893f, 1.84250797f, 2.15749203f, 2.38240107f, 2.56974702f, 2.77849817f, 3.08480528f, 3.33241689f, 3.5231164f, 3.7207716f, PAST_THE_END, PAST_THE_END,
        0.0f, 0.308067982f, 0.52620389f, 0.754762725f, 1.09510798f, 1.3660254f, 1.57919222f, 1.8247038f, 2.1752962f, 2.42080778f, 2.6339746f, 2.90489202f, 3.24523728f, 3.47379611f, 3.69193202f, PAST_THE_END, PAST_THE_END,
        0.0f, 0.391231658f, 0.686490358f, 1.12570469f, 1.46423929f, 1.77302066f, 2.22697934f, 2.53576071f, 2.87429531f, 3.31350964f, 3.60876834f, PAST_THE_END, PAST_THE_END,
        0.0f, 0.633974596f, 1.3660254f, 2.0f, 2.6339746f, 3.3660254f, PAST_THE_END, PAST_THE_END,
        0.0f, PAST_THE_END, PAST_THE_END,
};

//------------------------------------------------------------------------------
// Function declarations

static inline void Locate(const float x, const float y, const float z, int *const zone, float *const angle);
static inline int CellOf(const int zone, const float angle);
static inline void Mark(RumboCoverage *const coverage, const int cell);

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Marks every cell empty.
 * @param coverage Coverage.
 */
void RumboCoverageInitialise(RumboCoverage *const coverage) {
    for (int word = 0; word < RUMBO_COVERAGE_NUMBER_OF_WORDS; word++) {
        coverage->occupied[word] = 0;
    }
}

/**
 * @brief Zone and diamond angle of the direction (x, y, z); zone negative for a zero or
 * non-finite vector. Straight-line code without square roots, one division for the zone
 * and one for the angle, so that a loop over a batch of directions vectorises.
 */
static inline void Locate(const float x, const float y, const float z, int *const zone, float *const angle) {
    // No operation that can raise a floating-point exception is conditional (selects pick
    // values already computed): compilers may then keep the code straight.
    const float squared = x * x + y * y + z * z;
    const int valid = (squared > 0.0f) & (squared <= FLT_MAX);
    const float c = (z * (float) fabsf(z)) / (squared + (float) (squared == 0.0f)); // c·|c|, never 0/0 ((float): avr-libc's fabsf is its fabs)
    const int edges = (RumboFlashFloat(&zoneEdgeSigned[0]) >= c) + (RumboFlashFloat(&zoneEdgeSigned[1]) >= c) + (RumboFlashFloat(&zoneEdgeSigned[2]) >= c) + (RumboFlashFloat(&zoneEdgeSigned[3]) >= c) + (RumboFlashFloat(&zoneEdgeSigned[4]) >= c) +
                      (RumboFlashFloat(&zoneEdgeSigned[5]) >= c) + (RumboFlashFloat(&zoneEdgeSigned[6]) >= c) + (RumboFlashFloat(&zoneEdgeSigned[7]) >= c) + (RumboFlashFloat(&zoneEdgeSigned[8]) >= c);
    *zone = edges - (1 - valid) * 1000;
    // Diamond angle: 1 - r for y >= 0 (including -0), 3 + r below, r = x / (|x| + |y|)
    // (the quadrant formulas y / (x + y), 1 - x / (y - x), ... in one expression).
    const float extent = fabsf(x) + fabsf(y);
    const float r = x / (extent + (float) (extent == 0.0f)); // 0 at the poles
    const float side = (y >= 0.0f) ? -1.0f : 1.0f;
    *angle = 2.0f + side * (1.0f + r);
}

/**
 * @brief Cell of a zone and diamond angle: the estimate angle · n / 4 is within one
 * sector (the diamond angle is within 4° of longitude, less than a cell, ≥ 21°), and one
 * comparison with each neighbouring edge corrects it.
 */
static inline int CellOf(const int zone, const float angle) {
    const int estimate = (int) (angle * RumboFlashFloat(&zoneQuarterCells[zone])); // 0 … n
    const float *const edge = &cellEdge[RumboFlashByte(&zoneFirstEdge[zone]) + estimate];
    return RumboFlashByte(&zoneFirstCell[zone]) + estimate + (angle >= RumboFlashFloat(&edge[1])) - (angle < RumboFlashFloat(&edge[0]));
}

/**
 * @brief Marks a cell occupied.
 */
static inline void Mark(RumboCoverage *const coverage, const int cell) {
    const unsigned int bit = (unsigned int) cell;
    coverage->occupied[bit / 32u] |= (uint32_t) 1 << (bit % 32u);
}

/**
 * @brief Cell (0 … 99) of a direction, numbered as
 * rumbo.assess.coverage.SphereCells(100).index.
 * @param direction Any non-zero vector.
 * @return The cell, or -1 for a zero or non-finite vector.
 */
int RumboCoverageCell(const RumboVector direction) {
    int zone;
    float angle;
    Locate(direction.axis.x, direction.axis.y, direction.axis.z, &zone, &angle);
    return (zone < 0) ? -1 : CellOf(zone, angle);
}

/**
 * @brief Marks the cell of a direction occupied (zero and non-finite vectors are ignored).
 * @param coverage Coverage.
 * @param direction Direction.
 */
void RumboCoverageAdd(RumboCoverage *const coverage, const RumboVector direction) {
    const int cell = RumboCoverageCell(direction);
    if (cell >= 0) {
        Mark(coverage, cell);
    }
}

/**
 * @brief Marks the cells of the directions sample - centre of the first count samples
 * of a batch (zero and non-finite directions are ignored): RumboCoverageAdd for each, in
 * a loop over the whole batch that compilers vectorise.
 * @param coverage Coverage.
 * @param x, y, z Components of the samples (RUMBO_COVERAGE_BATCH_SIZE each; entries from
 * count on are read but not used).
 * @param centre Point the directions are taken from.
 * @param count Samples to use, 0 … RUMBO_COVERAGE_BATCH_SIZE.
 */
void RumboCoverageAddBatch(RumboCoverage *const coverage, const float x[RUMBO_COVERAGE_BATCH_SIZE], const float y[RUMBO_COVERAGE_BATCH_SIZE],
                           const float z[RUMBO_COVERAGE_BATCH_SIZE], const float centre[3], const int count) {
    int zone[RUMBO_COVERAGE_BATCH_SIZE];
    float angle[RUMBO_COVERAGE_BATCH_SIZE];
    for (int index = 0; index < RUMBO_COVERAGE_BATCH_SIZE; index++) {
        Locate(x[index] - centre[0], y[index] - centre[1], z[index] - centre[2], &zone[index], &angle[index]);
    }
    for (int index = 0; index < count; index++) {
        if (zone[index] >= 0) {
            Mark(coverage, CellOf(zone[index], angle[index]));
        }
    }
}

/**
 * @brief Returns the number of occupied cells.
 * @param coverage Coverage.
 */
int RumboCoverageOccupiedCells(const RumboCoverage *const coverage) {
    int count = 0;
    for (int word = 0; word < RUMBO_COVERAGE_NUMBER_OF_WORDS; word++) {
        uint32_t bits = coverage->occupied[word];
        while (bits != 0) {
            bits &= bits - 1;
            count++;
        }
    }
    return count;
}

/**
 * @brief Returns the fraction of occupied cells (rumbo.assess.coverage.coverage_fraction).
 * @param coverage Coverage.
 */
float RumboCoverageFraction(const RumboCoverage *const coverage) {
    return (float) RumboCoverageOccupiedCells(coverage) / (float) RUMBO_COVERAGE_NUMBER_OF_CELLS;
}

//------------------------------------------------------------------------------
// End of file
