/**
 * @file RumboLinearAlgebra.h
 * @brief Small dense linear algebra (up to 10×10, row-major) used by the on-board fit:
 * Cholesky factorisation, triangular solves, a 3×3 solve and the cyclic Jacobi
 * eigen-decomposition of a symmetric matrix.
 */

#ifndef RUMBO_LINEAR_ALGEBRA_H
#define RUMBO_LINEAR_ALGEBRA_H

//------------------------------------------------------------------------------
// Includes

#include "RumboMath.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Largest matrix dimension these functions accept.
 */
#define RUMBO_LINEAR_ALGEBRA_MAXIMUM_SIZE (10)

/**
 * @brief Packed storage of a symmetric or lower-triangular size×size matrix: the lower
 * triangle row by row, entry (i, j), j ≤ i, at RumboLinearAlgebraPacked(i, j); size(size + 1)/2 floats.
 */
#define RUMBO_LINEAR_ALGEBRA_PACKED_LENGTH(size) (((size) * ((size) + 1)) / 2)

static inline int RumboLinearAlgebraPacked(const int i, const int j) {
    return ((i * (i + 1)) / 2) + j;
}

//------------------------------------------------------------------------------
// Function declarations

#ifdef __cplusplus
extern "C" {
#endif

int RumboLinearAlgebraCholesky(float *const matrix, const int size);

void RumboLinearAlgebraSolveLower(const float *const lower, const int size, float *const vector);

void RumboLinearAlgebraSolveLowerTransposed(const float *const lower, const int size, float *const vector);

int RumboLinearAlgebraSolve3(const float matrix[3][3], const float vector[3], float solution[3]);

int RumboLinearAlgebraCholeskyPacked(float *const matrix, const int size);

void RumboLinearAlgebraSolveLowerPacked(const float *const lower, const int size, float *const vector);

void RumboLinearAlgebraSolveLowerTransposedPacked(const float *const lower, const int size, float *const vector);

void RumboLinearAlgebraEigenSymmetric(float *const matrix, const int size, float *const eigenvalues, float *const eigenvectors);

#ifdef __cplusplus
}
#endif

#endif

//------------------------------------------------------------------------------
// End of file
