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

//------------------------------------------------------------------------------
// Function declarations

#ifdef __cplusplus
extern "C" {
#endif

int RumboLinearAlgebraCholesky(float *const matrix, const int size);

void RumboLinearAlgebraSolveLower(const float *const lower, const int size, float *const vector);

void RumboLinearAlgebraSolveLowerTransposed(const float *const lower, const int size, float *const vector);

int RumboLinearAlgebraSolve3(const float matrix[3][3], const float vector[3], float solution[3]);

void RumboLinearAlgebraEigenSymmetric(float *const matrix, const int size, float *const eigenvalues, float *const eigenvectors);

#ifdef __cplusplus
}
#endif

#endif

//------------------------------------------------------------------------------
// End of file
