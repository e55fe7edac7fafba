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
 * @brief Power-iteration steps per noise iteration, each from the previous one's vector.
 * μ_max is far above the other eigenvalues (μ_max = 1/s, the others 1/s' for the
 * variances of other quadrics than the ellipsoid): each step shrinks the other
 * components by the ratio μ₂/μ_max, at most 0.59 over the shared vectors and under 0.1 on
 * most, so 3 × 24 steps leave the vector within float rounding of the eigenvector.
 */
#define POWER_STEPS (24)

/**
 * @brief Floats of the packed 10×10 Cholesky factor.
 */
#define PACKED (RUMBO_LINEAR_ALGEBRA_PACKED_LENGTH(DESIGN_TERMS))

/**
 * @brief Inverse-iteration steps for the null vector of noise-free samples, and the first
 * shift (a share of the trace) that makes the singular scatter matrix positive definite.
 */
#define NULL_VECTOR_STEPS (3)
#define NULL_VECTOR_SHIFT (1e-6f)

//------------------------------------------------------------------------------
// Function declarations

static float Correction(const float moments[MOMENTS], const int exponents[3], const float noise);
static float PowerStep(const float moments[MOMENTS], const float lower[PACKED], const float noise, float vector[DESIGN_TERMS]);
static void Normalise(float vector[DESIGN_TERMS]);
static RumboResult NullVector(const float moments[MOMENTS], float lower[PACKED], float quadric[DESIGN_TERMS]);

//------------------------------------------------------------------------------
// Functions

/**
 * @brief The noise correction of one moment: the corrected moment of adjusted least
 * squares is M + s·first + s²·second, each Σ y1^a y2^b y3^c replaced by
 * Σ He_a(y1) He_b(y2) He_c(y3) (rumbo.fit.als), He₂ = y² − s, He₃ = y³ − 3 s y,
 * He₄ = y⁴ − 6 s y² + 3 s², whose expectation is the noise-free moment when s is the noise
 * variance. Returns −first − noise·second (the entries of N1 − s N2), from the moments of
 * lower degree, without a table: C(n, 2) of each axis for s¹, their products over pairs of
 * axes and 3 for an axis of degree 4 for s².
 */
static float Correction(const float moments[MOMENTS], const int exponents[3], const float noise) {
    int pairs[3]; // C(n, 2) = −(the coefficient of s y^(n − 2) in He_n)
    for (int axis = 0; axis < 3; axis++) {
        pairs[axis] = (exponents[axis] * (exponents[axis] - 1)) / 2;
    }
    const int a = exponents[0], b = exponents[1], c = exponents[2];
    float first = 0.0f; // minus the coefficient of s
    if (pairs[0] != 0) {
        first += (float) pairs[0] * moments[RumboMomentsIndex(a - 2, b, c)];
    }
    if (pairs[1] != 0) {
        first += (float) pairs[1] * moments[RumboMomentsIndex(a, b - 2, c)];
    }
    if (pairs[2] != 0) {
        first += (float) pairs[2] * moments[RumboMomentsIndex(a, b, c - 2)];
    }
    float second = 0.0f; // the coefficient of s²
    if ((a == 4) || (b == 4) || (c == 4)) {
        second += 3.0f * moments[0];
    }
    if ((pairs[0] != 0) && (pairs[1] != 0)) {
        second += (float) (pairs[0] * pairs[1]) * moments[RumboMomentsIndex(a - 2, b - 2, c)];
    }
    if ((pairs[0] != 0) && (pairs[2] != 0)) {
        second += (float) (pairs[0] * pairs[2]) * moments[RumboMomentsIndex(a - 2, b, c - 2)];
    }
    if ((pairs[1] != 0) && (pairs[2] != 0)) {
        second += (float) (pairs[1] * pairs[2]) * moments[RumboMomentsIndex(a, b - 2, c - 2)];
    }
    return first - noise * second;
}

/**
 * @brief Scales a vector to unit length.
 */
static void Normalise(float vector[DESIGN_TERMS]) {
    float squared = 0.0f;
    for (int i = 0; i < DESIGN_TERMS; i++) {
        squared += vector[i] * vector[i];
    }
    const float gain = 1.0f / sqrtf(squared);
    for (int i = 0; i < DESIGN_TERMS; i++) {
        vector[i] *= gain;
    }
}

/**
 * @brief One power-iteration step on A = L⁻¹ (N1 − s N2) L⁻ᵀ without the matrix: vector
 * (unit) ← A·vector, scaled to unit length; returns the Rayleigh quotient vectorᵀ A vector.
 * N1 − s N2 is built entry by entry from the moments (Correction), L is packed: the step
 * needs 10 floats besides them.
 */
static float PowerStep(const float moments[MOMENTS], const float lower[PACKED], const float noise, float vector[DESIGN_TERMS]) {
    RumboLinearAlgebraSolveLowerTransposedPacked(lower, DESIGN_TERMS, vector); // u = L⁻ᵀ v
    float product[DESIGN_TERMS]; // (N1 − s N2) u
    for (int i = 0; i < DESIGN_TERMS; i++) {
        product[i] = 0.0f;
    }
    for (int i = 0; i < DESIGN_TERMS; i++) {
        for (int j = 0; j <= i; j++) {
            int exponents[3];
            const float coefficient = RumboMomentsScatterMonomial(i, j, exponents);
            const float entry = coefficient * Correction(moments, exponents, noise);
            product[i] += entry * vector[j];
            if (j != i) {
                product[j] += entry * vector[i];
            }
        }
    }
    float rayleigh = 0.0f; // vᵀ A v = uᵀ (N1 − s N2) u
    for (int i = 0; i < DESIGN_TERMS; i++) {
        rayleigh += vector[i] * product[i];
    }
    RumboLinearAlgebraSolveLowerPacked(lower, DESIGN_TERMS, product); // A v = L⁻¹ (N1 − s N2) u
    for (int i = 0; i < DESIGN_TERMS; i++) {
        vector[i] = product[i];
    }
    Normalise(vector);
    return rayleigh;
}

/**
 * @brief Samples without noise (to float's resolution): the scatter matrix S is singular
 * and the quadric is its null vector, found by inverse iteration on S + εI (ε a small
 * share of the trace, raised until the factorisation succeeds), in lower's memory.
 * @return RumboResultOk, or RumboResultNotAnEllipsoid (no shift gives a factor).
 */
static RumboResult NullVector(const float moments[MOMENTS], float lower[PACKED], float quadric[DESIGN_TERMS]) {
    float trace = 0.0f;
    for (int i = 0; i < DESIGN_TERMS; i++) {
        trace += RumboMomentsScatterEntry(moments, i, i);
    }
    int factored = 0;
    float shift = NULL_VECTOR_SHIFT * trace;
    for (int attempt = 0; (attempt < 4) && (factored == 0); attempt++, shift *= 100.0f) {
        for (int i = 0; i < DESIGN_TERMS; i++) {
            for (int j = 0; j <= i; j++) {
                lower[RumboLinearAlgebraPacked(i, j)] = RumboMomentsScatterEntry(moments, i, j) + ((i == j) ? shift : 0.0f);
            }
        }
        factored = RumboLinearAlgebraCholeskyPacked(lower, DESIGN_TERMS);
    }
    if (factored == 0) {
        return RumboResultNotAnEllipsoid;
    }
    for (int i = 0; i < DESIGN_TERMS; i++) {
        quadric[i] = 1.0f;
    }
    for (int step = 0; step < NULL_VECTOR_STEPS; step++) {
        RumboLinearAlgebraSolveLowerPacked(lower, DESIGN_TERMS, quadric);
        RumboLinearAlgebraSolveLowerTransposedPacked(lower, DESIGN_TERMS, quadric);
        Normalise(quadric);
    }
    return RumboResultOk;
}

/**
 * @brief Adjusted least squares on centred moments (rumbo.fit.als.fit_als, shape "full"):
 * the corrected scatter S_als(s) = S − s N1 + s² N2 (S the scatter matrix of the moments,
 * N1 and N2 those of their noise corrections) is singular at the noise variance s, the
 * smallest root of λ_min(S_als(s)) = 0, approached from s = 0 by NOISE_ITERATIONS steps
 * of s ← 1 / μ_max(L⁻¹ (N1 − s N2) L⁻ᵀ) with S = L Lᵀ; the quadric is the null vector
 * L⁻ᵀ w (w the eigenvector of μ_max). Unlike Li–Griffiths' fit it does not force an
 * ellipsoid: the quadric may be none (refused after this step).
 *
 * In fixed, small memory (an 8-bit MCU's 2 KB): L packed (55 floats), μ_max and w by power
 * iteration with A applied through L and the moments (PowerStep), never stored; the
 * quadric buffer holds w.
 * @param largestNoiseVariance The smallest variance of the samples: the root is below it.
 * @return RumboResultOk, or RumboResultNotAnEllipsoid (no root below it).
 */
RumboResult RumboAlsFitQuadric(const float moments[MOMENTS], const float largestNoiseVariance, float quadric[DESIGN_TERMS]) {
    float lower[PACKED];
    for (int i = 0; i < DESIGN_TERMS; i++) {
        for (int j = 0; j <= i; j++) {
            lower[RumboLinearAlgebraPacked(i, j)] = RumboMomentsScatterEntry(moments, i, j);
        }
    }
    if (RumboLinearAlgebraCholeskyPacked(lower, DESIGN_TERMS) == 0) {
        return NullVector(moments, lower, quadric);
    }
    float *const vector = quadric; // w, then the quadric L⁻ᵀ w
    for (int i = 0; i < DESIGN_TERMS; i++) {
        vector[i] = 1.0f;
    }
    Normalise(vector);
    float noise = 0.0f;
    for (int iteration = 0; iteration < NOISE_ITERATIONS; iteration++) {
        float largest = 0.0f;
        for (int step = 0; step < POWER_STEPS; step++) {
            largest = PowerStep(moments, lower, noise, vector);
        }
        if ((largest > 0.0f) == 0) {
            return RumboResultNotAnEllipsoid;
        }
        noise = 1.0f / largest;
    }
    if ((noise <= largestNoiseVariance) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    RumboLinearAlgebraSolveLowerTransposedPacked(lower, DESIGN_TERMS, vector);
    return RumboResultOk;
}

//------------------------------------------------------------------------------
// End of file
