/**
 * @file RumboAls.c
 * @brief Adjusted least squares on the centred moments (see RumboAls.h).
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboAls.h"
#include "RumboLinearAlgebra.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Number of moments and of design terms (shorter names for this file).
 */
#define MOMENTS (RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS)
#define DESIGN_TERMS (RUMBO_MOMENTS_DESIGN_TERMS)

/**
 * @brief Fixed-point iterations of the noise variance in the adjusted least squares fit
 * (s ← 1 / μ_max(L⁻¹ (N1 − s N2) L⁻ᵀ) from s = 0). Each one multiplies the distance to the
 * root by about s, the noise variance over the squared spread of the samples (below 1e-2
 * for noise up to 3 % of the field, even on a ±10° band), so 3 leave s within 2e-4 of the
 * root (1e-5 on a ±30° band) and the fit within float rounding of the converged one
 * (benchmarks/c_accuracy.py: within 0.009 offset standard errors of Python's float64
 * ALS). A fixed number: Solve always takes the same time.
 */
#define NOISE_ITERATIONS (3)

/**
 * @brief hermite[k][j]: the coefficient of y^j in the Hermite polynomial He_k(y; s), whose
 * expectation over y = y₀ + e, e ~ N(0, s), is y₀^k; that term carries s^((k − j) / 2):
 * He₂ = y² − s, He₃ = y³ − 3 s y, He₄ = y⁴ − 6 s y² + 3 s² (rumbo.fit.als).
 */
static const float hermite[5][5] = {
    {1.0f, 0.0f, 0.0f, 0.0f, 0.0f},
    {0.0f, 1.0f, 0.0f, 0.0f, 0.0f},
    {-1.0f, 0.0f, 1.0f, 0.0f, 0.0f},
    {0.0f, -3.0f, 0.0f, 1.0f, 0.0f},
    {3.0f, 0.0f, -6.0f, 0.0f, 1.0f},
};

//------------------------------------------------------------------------------
// Function declarations

static void CorrectionTerms(const float moments[MOMENTS], float first[MOMENTS], float second[MOMENTS]);
static void Congruence(const float lower[DESIGN_TERMS * DESIGN_TERMS], float matrix[DESIGN_TERMS * DESIGN_TERMS]);
static float LargestEigenpair(float matrix[DESIGN_TERMS * DESIGN_TERMS], float vector[DESIGN_TERMS]);
static RumboResult NullVector(const float moments[MOMENTS], float quadric[DESIGN_TERMS]);

//------------------------------------------------------------------------------
// Functions

/**
 * @brief The corrected moments of adjusted least squares are C(s) = M + s·first + s²·second:
 * each moment Σ y1^a y2^b y3^c becomes Σ He_a(y1) He_b(y2) He_c(y3) (rumbo.fit.als), whose
 * expectation is the noise-free moment when s is the noise variance. Reads only the
 * uncorrected moments: first and second are separate arrays.
 */
static void CorrectionTerms(const float moments[MOMENTS], float first[MOMENTS], float second[MOMENTS]) {
    for (int index = 0; index < MOMENTS; index++) {
        const int p = rumboMomentsExponents[index][0];
        const int q = rumboMomentsExponents[index][1];
        const int r = rumboMomentsExponents[index][2];
        float terms[3] = {0.0f, 0.0f, 0.0f}; // coefficients of s⁰ (the moment itself), s¹ and s²
        for (int i = 0; i <= p; i++) {
            for (int j = 0; j <= q; j++) {
                for (int k = 0; k <= r; k++) {
                    const float weight = hermite[p][i] * hermite[q][j] * hermite[r][k];
                    if (weight != 0.0f) { // then p − i, q − j and r − k are even
                        terms[(p + q + r - i - j - k) / 2] += weight * moments[RumboMomentsIndex(i, j, k)];
                    }
                }
            }
        }
        first[index] = terms[1];
        second[index] = terms[2];
    }
}

/**
 * @brief matrix ← L⁻¹ matrix L⁻ᵀ (symmetric 10×10, row-major; L from Cholesky), then
 * symmetrised against rounding.
 */
static void Congruence(const float lower[DESIGN_TERMS * DESIGN_TERMS], float matrix[DESIGN_TERMS * DESIGN_TERMS]) {
    for (int column = 0; column < DESIGN_TERMS; column++) { // L⁻¹ X, column by column
        float vector[DESIGN_TERMS];
        for (int i = 0; i < DESIGN_TERMS; i++) {
            vector[i] = matrix[i * DESIGN_TERMS + column];
        }
        RumboLinearAlgebraSolveLower(lower, DESIGN_TERMS, vector);
        for (int i = 0; i < DESIGN_TERMS; i++) {
            matrix[i * DESIGN_TERMS + column] = vector[i];
        }
    }
    for (int row = 0; row < DESIGN_TERMS; row++) { // (L⁻¹ X) L⁻ᵀ, row by row
        RumboLinearAlgebraSolveLower(lower, DESIGN_TERMS, &matrix[row * DESIGN_TERMS]);
    }
    for (int i = 0; i < DESIGN_TERMS; i++) {
        for (int j = i + 1; j < DESIGN_TERMS; j++) {
            const float mean = 0.5f * (matrix[i * DESIGN_TERMS + j] + matrix[j * DESIGN_TERMS + i]);
            matrix[i * DESIGN_TERMS + j] = mean;
            matrix[j * DESIGN_TERMS + i] = mean;
        }
    }
}

/**
 * @brief The largest eigenvalue of a symmetric 10×10 matrix (destroyed) and, if vector is
 * not NULL, its unit eigenvector (Jacobi rotations).
 */
static float LargestEigenpair(float matrix[DESIGN_TERMS * DESIGN_TERMS], float vector[DESIGN_TERMS]) {
    float eigenvalues[DESIGN_TERMS];
    float eigenvectors[DESIGN_TERMS * DESIGN_TERMS];
    RumboLinearAlgebraEigenSymmetric(matrix, DESIGN_TERMS, eigenvalues, (vector != NULL) ? eigenvectors : NULL);
    int best = 0;
    for (int i = 1; i < DESIGN_TERMS; i++) {
        if (eigenvalues[i] > eigenvalues[best]) {
            best = i;
        }
    }
    if (vector != NULL) {
        for (int i = 0; i < DESIGN_TERMS; i++) {
            vector[i] = eigenvectors[i * DESIGN_TERMS + best];
        }
    }
    return eigenvalues[best];
}

/**
 * @brief Samples without noise (to float's resolution): the scatter matrix is singular and
 * the quadric is its null vector, the eigenvector of its smallest eigenvalue (s = 0).
 * @return RumboResultOk.
 */
static RumboResult NullVector(const float moments[MOMENTS], float quadric[DESIGN_TERMS]) {
    float scatter[DESIGN_TERMS * DESIGN_TERMS];
    RumboMomentsScatter(moments, scatter);
    for (int i = 0; i < DESIGN_TERMS * DESIGN_TERMS; i++) {
        scatter[i] = -scatter[i]; // the smallest eigenvalue as the largest
    }
    (void) LargestEigenpair(scatter, quadric);
    return RumboResultOk;
}

/**
 * @brief Adjusted least squares on centred moments (rumbo.fit.als.fit_als, shape "full"):
 * the corrected scatter S_als(s) = S − s N1 + s² N2 (S the scatter matrix of the moments,
 * −N1 and N2 that of their correction terms) is singular at the noise variance s, the
 * smallest root of λ_min(S_als(s)) = 0, approached from s = 0 by NOISE_ITERATIONS steps
 * of s ← 1 / μ_max(L⁻¹ (N1 − s N2) L⁻ᵀ) with S = L Lᵀ; the quadric is the null vector
 * L⁻ᵀ w (w the eigenvector of μ_max). Unlike Li–Griffiths' fit it does not force an
 * ellipsoid: the quadric may be none (refused after this step).
 * @param largestNoiseVariance The smallest variance of the samples: the root is below it.
 * @return RumboResultOk, or RumboResultNotAnEllipsoid (no root below it).
 */
RumboResult RumboAlsFitQuadric(const float moments[MOMENTS], const float largestNoiseVariance, float quadric[DESIGN_TERMS]) {
    float lower[DESIGN_TERMS * DESIGN_TERMS];
    RumboMomentsScatter(moments, lower);
    if (RumboLinearAlgebraCholesky(lower, DESIGN_TERMS) == 0) {
        return NullVector(moments, quadric);
    }
    float linear[DESIGN_TERMS * DESIGN_TERMS]; // L⁻¹ N1 L⁻ᵀ
    float quadratic[DESIGN_TERMS * DESIGN_TERMS]; // L⁻¹ N2 L⁻ᵀ
    {
        float first[MOMENTS], second[MOMENTS];
        CorrectionTerms(moments, first, second);
        RumboMomentsScatter(first, linear);
        RumboMomentsScatter(second, quadratic);
    }
    for (int i = 0; i < DESIGN_TERMS * DESIGN_TERMS; i++) {
        linear[i] = -linear[i];
    }
    Congruence(lower, linear);
    Congruence(lower, quadratic);
    float noise = 0.0f;
    float vector[DESIGN_TERMS];
    for (int iteration = 0; iteration < NOISE_ITERATIONS; iteration++) {
        float matrix[DESIGN_TERMS * DESIGN_TERMS];
        for (int i = 0; i < DESIGN_TERMS * DESIGN_TERMS; i++) {
            matrix[i] = linear[i] - noise * quadratic[i];
        }
        const float largest = LargestEigenpair(matrix, (iteration == (NOISE_ITERATIONS - 1)) ? vector : NULL);
        if ((largest > 0.0f) == 0) {
            return RumboResultNotAnEllipsoid;
        }
        noise = 1.0f / largest;
    }
    if ((noise <= largestNoiseVariance) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    RumboLinearAlgebraSolveLowerTransposed(lower, DESIGN_TERMS, vector);
    for (int i = 0; i < DESIGN_TERMS; i++) {
        quadric[i] = vector[i];
    }
    return RumboResultOk;
}

//------------------------------------------------------------------------------
// End of file
