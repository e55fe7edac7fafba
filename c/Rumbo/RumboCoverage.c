/**
 * @file RumboCoverage.c
 * @brief Which of the 100 equal-area cells of the sphere of directions hold a sample: the
 * port of rumbo.coverage.SphereCells(100), one bit per cell.
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboCoverage.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Zones of the partition, north cap to south cap.
 */
#define NUMBER_OF_ZONES (10)

/**
 * @brief Bands of z (cosine of the colatitude) of height 2/100: every zone edge of
 * SphereCells(100) (z = 1, 0.98, 0.86, 0.64, 0.34, 0, -0.34, ...) falls on a band edge,
 * because the cells have equal area and the area of a band is proportional to its height.
 */
#define NUMBER_OF_BANDS (RUMBO_COVERAGE_NUMBER_OF_CELLS)

/**
 * @brief Zone of each band, band b covering 1 - (b + 1)/50 < z <= 1 - b/50.
 */
static const unsigned char bandZone[NUMBER_OF_BANDS] = {
    0, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 3, 3, 3, 3, 3, 3, 3,
    3, 3, 3, 3, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4,
    5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 6, 6, 6, 6, 6, 6, 6, 6,
    6, 6, 6, 6, 6, 6, 6, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 8, 8, 8, 8, 8, 8, 9,
};

/**
 * @brief Cells in each zone (SphereCells(100).counts) and index of each zone's first cell.
 */
static const int zoneCells[NUMBER_OF_ZONES] = {1, 6, 11, 15, 17, 17, 15, 11, 6, 1};
static const int zoneFirstCell[NUMBER_OF_ZONES] = {0, 1, 7, 18, 33, 50, 67, 82, 93, 99};

/**
 * @brief Start longitude of every cell, 2πk/n for sector k of a zone of n cells, as a
 * "diamond angle" in [0, 4): quadrant q plus tan(φ)/(1 + tan(φ)) for the angle φ into the
 * quadrant. It is monotonic in longitude and needs one division instead of atan2.0f.
 */
static const float cellStart[RUMBO_COVERAGE_NUMBER_OF_CELLS] = {
        0.0f,
        0.0f, 0.633974596f, 1.3660254f, 2.0f, 2.6339746f, 3.3660254f,
        0.0f, 0.391231658f, 0.686490358f, 1.12570469f, 1.46423929f, 1.77302066f, 2.22697934f, 2.53576071f, 2.87429531f, 3.31350964f, 3.60876834f,
        0.0f, 0.308067982f, 0.52620389f, 0.754762725f, 1.09510798f, 1.3660254f, 1.57919222f, 1.8247038f, 2.1752962f, 2.42080778f, 2.6339746f, 2.90489202f, 3.24523728f, 3.47379611f, 3.69193202f,
        0.0f, 0.279228404f, 0.476883605f, 0.66758311f, 0.91519472f, 1.22150183f, 1.43025298f, 1.61759893f, 1.84250797f, 2.15749203f, 2.38240107f, 2.56974702f, 2.77849817f, 3.08480528f, 3.33241689f, 3.5231164f, 3.7207716f,
        0.0f, 0.279228404f, 0.476883605f, 0.66758311f, 0.91519472f, 1.22150183f, 1.43025298f, 1.61759893f, 1.84250797f, 2.15749203f, 2.38240107f, 2.56974702f, 2.77849817f, 3.08480528f, 3.33241689f, 3.5231164f, 3.7207716f,
        0.0f, 0.308067982f, 0.52620389f, 0.754762725f, 1.09510798f, 1.3660254f, 1.57919222f, 1.8247038f, 2.1752962f, 2.42080778f, 2.6339746f, 2.90489202f, 3.24523728f, 3.47379611f, 3.69193202f,
        0.0f, 0.391231658f, 0.686490358f, 1.12570469f, 1.46423929f, 1.77302066f, 2.22697934f, 2.53576071f, 2.87429531f, 3.31350964f, 3.60876834f,
        0.0f, 0.633974596f, 1.3660254f, 2.0f, 2.6339746f, 3.3660254f,
        0.0f,
};

//------------------------------------------------------------------------------
// Function declarations

static float DiamondAngle(const float x, const float y);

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
 * @brief Diamond angle of (x, y) in [0, 4), monotonic in atan2(y, x) mod 2π.
 */
static float DiamondAngle(const float x, const float y) {
    if (y >= 0.0f) {
        return (x > 0.0f) ? y / (x + y) : 1.0f - x / (y - x);
    }
    return (x < 0.0f) ? 2.0f + y / (x + y) : 3.0f + x / (x - y);
}

/**
 * @brief Cell (0 … 99) of a direction, numbered as rumbo.coverage.SphereCells(100).index.
 * @param direction Any non-zero vector.
 * @return The cell, or -1 for a zero or non-finite vector.
 */
int RumboCoverageCell(const RumboVector direction) {
    const float squared = RumboVectorDot(direction, direction);
    if ((squared > 0.0f) == 0 || isfinite(squared) == 0) {
        return -1;
    }
    const float z = direction.axis.z / sqrtf(squared);
    int band = (int) ((1.0f - z) * (0.5f * (float) NUMBER_OF_BANDS));
    if (band > (NUMBER_OF_BANDS - 1)) {
        band = NUMBER_OF_BANDS - 1;
    } else if (band < 0) {
        band = 0;
    }
    const int zone = bandZone[band];
    const int cells = zoneCells[zone];
    const int first = zoneFirstCell[zone];
    if (cells == 1) {
        return first;
    }
    const float angle = DiamondAngle(direction.axis.x, direction.axis.y);
    // The diamond angle is within 4° of longitude, less than a cell (≥ 21°): one step corrects it.
    int sector = (int) (angle * (0.25f * (float) cells));
    if (sector > (cells - 1)) {
        sector = cells - 1;
    }
    if ((sector < (cells - 1)) && (angle >= cellStart[first + sector + 1])) {
        sector++;
    } else if ((sector > 0) && (angle < cellStart[first + sector])) {
        sector--;
    }
    return first + sector;
}

/**
 * @brief Marks the cell of a direction occupied (zero and non-finite vectors are ignored).
 * @param coverage Coverage.
 * @param direction Direction.
 */
void RumboCoverageAdd(RumboCoverage *const coverage, const RumboVector direction) {
    const int cell = RumboCoverageCell(direction);
    if (cell >= 0) {
        coverage->occupied[cell / 32] |= (uint32_t) 1 << (cell % 32);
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
 * @brief Returns the fraction of occupied cells (rumbo.coverage.coverage_fraction).
 * @param coverage Coverage.
 */
float RumboCoverageFraction(const RumboCoverage *const coverage) {
    return (float) RumboCoverageOccupiedCells(coverage) / (float) RUMBO_COVERAGE_NUMBER_OF_CELLS;
}

//------------------------------------------------------------------------------
// End of file
