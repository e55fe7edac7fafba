/**
 * @file RumboLinearAlgebra.c
 * @brief Small dense linear algebra (up to 10×10, row-major) used by the on-board fit:
 * Cholesky factorisation, triangular solves, a 3×3 solve and the cyclic Jacobi
 * eigen-decomposition of a symmetric matrix.
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboLinearAlgebra.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Jacobi sweeps before giving up (convergence is quadratic: 6×6 takes about 6, 10×10 about 8).
 */
#define MAXIMUM_SWEEPS (30)

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Cholesky factorisation A = L Lᵀ in place (the lower triangle receives L; the
 * strict upper triangle is left as it was).
 * @param matrix Symmetric size×size matrix, row-major.
 * @param size Dimension (≤ RUMBO_LINEAR_ALGEBRA_MAXIMUM_SIZE).
 * @return 1 on success, 0 if the matrix is not (numerically) positive definite.
 */
int RumboLinearAlgebraCholesky(float *const matrix, const int size) {
    for (int j = 0; j < size; j++) {
        float pivot = matrix[j * size + j];
        for (int k = 0; k < j; k++) {
            pivot -= matrix[j * size + k] * matrix[j * size + k];
        }
        if ((pivot > 0.0f) == 0 || isfinite(pivot) == 0) {
            return 0;
        }
        const float root = sqrtf(pivot);
        matrix[j * size + j] = root;
        for (int i = j + 1; i < size; i++) {
            float value = matrix[i * size + j];
            for (int k = 0; k < j; k++) {
                value -= matrix[i * size + k] * matrix[j * size + k];
            }
            matrix[i * size + j] = value / root;
        }
    }
    return 1;
}

/**
 * @brief Solves L x = b in place (L from RumboLinearAlgebraCholesky).
 */
void RumboLinearAlgebraSolveLower(const float *const lower, const int size, float *const vector) {
    for (int i = 0; i < size; i++) {
        float value = vector[i];
        for (int k = 0; k < i; k++) {
            value -= lower[i * size + k] * vector[k];
        }
        vector[i] = value / lower[i * size + i];
    }
}

/**
 * @brief Solves Lᵀ x = b in place (L from RumboLinearAlgebraCholesky).
 */
void RumboLinearAlgebraSolveLowerTransposed(const float *const lower, const int size, float *const vector) {
    for (int i = size - 1; i >= 0; i--) {
        float value = vector[i];
        for (int k = i + 1; k < size; k++) {
            value -= lower[k * size + i] * vector[k];
        }
        vector[i] = value / lower[i * size + i];
    }
}

/**
 * @brief RumboLinearAlgebraCholesky on packed storage (RumboLinearAlgebraPacked): the
 * same operations in the same order, in half the memory.
 */
int RumboLinearAlgebraCholeskyPacked(float *const matrix, const int size) {
    for (int j = 0; j < size; j++) {
        float *const rowJ = &matrix[RumboLinearAlgebraPacked(j, 0)];
        float pivot = rowJ[j];
        for (int k = 0; k < j; k++) {
            pivot -= rowJ[k] * rowJ[k];
        }
        if ((pivot > 0.0f) == 0 || isfinite(pivot) == 0) {
            return 0;
        }
        const float root = sqrtf(pivot);
        rowJ[j] = root;
        for (int i = j + 1; i < size; i++) {
            float *const rowI = &matrix[RumboLinearAlgebraPacked(i, 0)];
            float value = rowI[j];
            for (int k = 0; k < j; k++) {
                value -= rowI[k] * rowJ[k];
            }
            rowI[j] = value / root;
        }
    }
    return 1;
}

/**
 * @brief Solves L x = b in place (L packed, from RumboLinearAlgebraCholeskyPacked).
 */
void RumboLinearAlgebraSolveLowerPacked(const float *const lower, const int size, float *const vector) {
    for (int i = 0; i < size; i++) {
        const float *const row = &lower[RumboLinearAlgebraPacked(i, 0)];
        float value = vector[i];
        for (int k = 0; k < i; k++) {
            value -= row[k] * vector[k];
        }
        vector[i] = value / row[i];
    }
}

/**
 * @brief Solves Lᵀ x = b in place (L packed, from RumboLinearAlgebraCholeskyPacked).
 */
void RumboLinearAlgebraSolveLowerTransposedPacked(const float *const lower, const int size, float *const vector) {
    for (int i = size - 1; i >= 0; i--) {
        float value = vector[i];
        for (int k = i + 1; k < size; k++) {
            value -= lower[RumboLinearAlgebraPacked(k, i)] * vector[k];
        }
        vector[i] = value / lower[RumboLinearAlgebraPacked(i, i)];
    }
}

/**
 * @brief Solves a 3×3 system by Gaussian elimination with partial pivoting.
 * @return 1 on success, 0 if the matrix is singular.
 */
int RumboLinearAlgebraSolve3(const float matrix[3][3], const float vector[3], float solution[3]) {
    float a[3][4];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            a[i][j] = matrix[i][j];
        }
        a[i][3] = vector[i];
    }
    for (int column = 0; column < 3; column++) {
        int best = column;
        for (int row = column + 1; row < 3; row++) {
            if (fabsf(a[row][column]) > fabsf(a[best][column])) {
                best = row;
            }
        }
        if ((a[best][column] != 0.0f) == 0) {
            return 0;
        }
        for (int j = 0; j < 4; j++) {
            const float swap = a[column][j];
            a[column][j] = a[best][j];
            a[best][j] = swap;
        }
        for (int row = column + 1; row < 3; row++) {
            const float factor = a[row][column] / a[column][column];
            for (int j = column; j < 4; j++) {
                a[row][j] -= factor * a[column][j];
            }
        }
    }
    for (int i = 2; i >= 0; i--) {
        float value = a[i][3];
        for (int j = i + 1; j < 3; j++) {
            value -= a[i][j] * solution[j];
        }
        solution[i] = value / a[i][i];
    }
    return 1;
}

/**
 * @brief Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations.
 * @param matrix Symmetric size×size matrix, row-major; destroyed.
 * @param size Dimension (≤ RUMBO_LINEAR_ALGEBRA_MAXIMUM_SIZE).
 * @param eigenvalues The size eigenvalues (unsorted).
 * @param eigenvectors size×size, column k the unit eigenvector of eigenvalue k; NULL for
 * the eigenvalues alone (a third less work).
 */
void RumboLinearAlgebraEigenSymmetric(float *const matrix, const int size, float *const eigenvalues, float *const eigenvectors) {
    if (eigenvectors != NULL) {
        for (int i = 0; i < size; i++) {
            for (int j = 0; j < size; j++) {
                eigenvectors[i * size + j] = (i == j) ? 1.0f : 0.0f;
            }
        }
    }
    for (int sweep = 0; sweep < MAXIMUM_SWEEPS; sweep++) {
        float offDiagonal = 0.0f;
        float diagonal = 0.0f;
        for (int i = 0; i < size; i++) {
            diagonal += matrix[i * size + i] * matrix[i * size + i];
            for (int j = i + 1; j < size; j++) {
                offDiagonal += matrix[i * size + j] * matrix[i * size + j];
            }
        }
        if ((offDiagonal > 1e-14f * diagonal) == 0) {
            break;
        }
        for (int p = 0; p < size; p++) {
            for (int q = p + 1; q < size; q++) {
                const float apq = matrix[p * size + q];
                if (apq == 0.0f) {
                    continue;
                }
                const float theta = (matrix[q * size + q] - matrix[p * size + p]) / (2.0f * apq);
                // (float): avr-libc's fabsf and sqrtf are its double functions (double is 32-bit there)
                const float t = ((theta >= 0.0f) ? 1.0f : -1.0f) / ((float) fabsf(theta) + (float) sqrtf(theta * theta + 1.0f));
                const float c = 1.0f / sqrtf(t * t + 1.0f);
                const float s = t * c;
                for (int k = 0; k < size; k++) { // columns p and q
                    const float akp = matrix[k * size + p];
                    const float akq = matrix[k * size + q];
                    matrix[k * size + p] = c * akp - s * akq;
                    matrix[k * size + q] = s * akp + c * akq;
                }
                for (int k = 0; k < size; k++) { // rows p and q
                    const float apk = matrix[p * size + k];
                    const float aqk = matrix[q * size + k];
                    matrix[p * size + k] = c * apk - s * aqk;
                    matrix[q * size + k] = s * apk + c * aqk;
                }
                if (eigenvectors == NULL) {
                    continue;
                }
                for (int k = 0; k < size; k++) {
                    const float vkp = eigenvectors[k * size + p];
                    const float vkq = eigenvectors[k * size + q];
                    eigenvectors[k * size + p] = c * vkp - s * vkq;
                    eigenvectors[k * size + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    for (int i = 0; i < size; i++) {
        eigenvalues[i] = matrix[i * size + i];
    }
}

//------------------------------------------------------------------------------
// End of file
