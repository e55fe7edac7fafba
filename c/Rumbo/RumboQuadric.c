/**
 * @file RumboQuadric.c
 * @brief The spread check, Li–Griffiths' fit and the quadric as an ellipsoid (see
 * RumboQuadric.h).
 */

//------------------------------------------------------------------------------
// Includes

#include "RumboLinearAlgebra.h"
#include "RumboQuadric.h"

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Number of moments and of design terms (shorter names for this file).
 */
#define MOMENTS (RUMBO_ONLINE_CALIBRATOR_NUMBER_OF_MOMENTS)
#define DESIGN_TERMS (RUMBO_MOMENTS_DESIGN_TERMS)

/**
 * @brief Smallest ratio of the samples' smallest to largest variance (Python's
 * _FLATNESS_LIMIT): below it they lie on a line or in a plane.
 */
#define FLATNESS_LIMIT (1e-3f)

/**
 * @brief The fit reduced to its quadratic terms: M = S11 - S12 S22⁻¹ S21 (6×6, row-major)
 * and its trace, and X = S22⁻¹ S21 (by column of S21), which gives the linear terms and
 * the constant from the quadratic ones.
 */
typedef struct {
    float matrix[36];
    float linear[6][4];
    float trace;
} ReducedScatter;

//------------------------------------------------------------------------------
// Function declarations

static int ReduceScatter(const float moments[MOMENTS], ReducedScatter *const reduced);
static void ConstraintMatrix(float constraint[36]);
static int FactorShifted(const ReducedScatter *const reduced, const float constraint[36], float lower[36]);
static int LargestEigenvector(const float lower[36], const float constraint[36], float quadratic[6]);

//------------------------------------------------------------------------------
// Functions

/**
 * @brief Refuses a point, a line or a plane from the eigenvalues of the covariance
 * (rumbo.fit.quadric.check_spread), and gives the smallest of them.
 * @return RumboResultOk, RumboResultSamplesOnAPoint, ...OnALine or ...OnAPlane.
 */
RumboResult RumboQuadricCheckSpread(const float covariance[9], float *const smallestVariance) {
    float matrix[9];
    for (int index = 0; index < 9; index++) {
        matrix[index] = covariance[index];
    }
    float eigenvalues[3];
    float eigenvectors[9];
    RumboLinearAlgebraEigenSymmetric(matrix, 3, eigenvalues, eigenvectors);
    float smallest = eigenvalues[0], middle = eigenvalues[1], largest = eigenvalues[2];
    if (smallest > middle) {
        const float swap = smallest;
        smallest = middle;
        middle = swap;
    }
    if (middle > largest) {
        const float swap = middle;
        middle = largest;
        largest = swap;
    }
    if (smallest > middle) {
        const float swap = smallest;
        smallest = middle;
        middle = swap;
    }
    *smallestVariance = smallest;
    if ((largest > 0.0f) == 0) {
        return RumboResultSamplesOnAPoint;
    }
    if (middle < FLATNESS_LIMIT * largest) {
        return RumboResultSamplesOnALine;
    }
    if (smallest < FLATNESS_LIMIT * largest) {
        return RumboResultSamplesOnAPlane;
    }
    return RumboResultOk;
}

/**
 * @brief Reduces the scatter matrix of the moments to its quadratic terms:
 * M = S11 - S12 S22⁻¹ S21, with X = S22⁻¹ S21.
 * @return 1, or 0 if S22 (the linear terms and the constant) is not positive definite.
 */
static int ReduceScatter(const float moments[MOMENTS], ReducedScatter *const reduced) {
    float s22[16]; // the scatter matrix's entries are read from the moments when needed (RumboMomentsScatterEntry): no 10×10 matrix on the stack
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 4; j++) {
            s22[i * 4 + j] = RumboMomentsScatterEntry(moments, 6 + i, 6 + j);
        }
    }
    if (RumboLinearAlgebraCholesky(s22, 4) == 0) {
        return 0;
    }
    float (*const x)[4] = reduced->linear;
    for (int column = 0; column < 6; column++) {
        for (int i = 0; i < 4; i++) {
            x[column][i] = RumboMomentsScatterEntry(moments, 6 + i, column);
        }
        RumboLinearAlgebraSolveLower(s22, 4, x[column]);
        RumboLinearAlgebraSolveLowerTransposed(s22, 4, x[column]);
    }
    reduced->trace = 0.0f;
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            float value = RumboMomentsScatterEntry(moments, i, j);
            for (int k = 0; k < 4; k++) {
                value -= 0.5f * (RumboMomentsScatterEntry(moments, i, 6 + k) * x[j][k] + RumboMomentsScatterEntry(moments, j, 6 + k) * x[i][k]);
            }
            reduced->matrix[i * 6 + j] = value;
        }
        reduced->trace += reduced->matrix[i * 6 + i];
    }
    return 1;
}

/**
 * @brief The constraint 4J - I² = 1 (k = 4): C = [[-1, 1, 1], [1, -1, 1], [1, 1, -1]] ⊕ -4 I.
 */
static void ConstraintMatrix(float constraint[36]) {
    for (int i = 0; i < 36; i++) {
        constraint[i] = 0.0f;
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            constraint[i * 6 + j] = (i == j) ? -1.0f : 1.0f;
        }
        constraint[(3 + i) * 6 + 3 + i] = -4.0f;
    }
}

/**
 * @brief M v = λ C v has one positive λ (C has one positive eigenvalue). For σ < 0 between
 * the negative λs and it, M - σC = L Lᵀ is positive definite: factors it, trying
 * σ = -10⁻³, -10⁻⁵ and 0 times trace(M).
 * @return 1, or 0 if no shift gives a positive definite matrix.
 */
static int FactorShifted(const ReducedScatter *const reduced, const float constraint[36], float lower[36]) {
    static const float shifts[3] = {1e-3f, 1e-5f, 0.0f};
    int factored = 0;
    for (int attempt = 0; (attempt < 3) && (factored == 0); attempt++) {
        const float sigma = -shifts[attempt] * reduced->trace;
        for (int i = 0; i < 36; i++) {
            lower[i] = reduced->matrix[i] - sigma * constraint[i];
        }
        factored = RumboLinearAlgebraCholesky(lower, 6);
    }
    return factored;
}

/**
 * @brief The generalised eigenproblem as the symmetric L⁻¹ C L⁻ᵀ w = w / (λ - σ), whose
 * largest eigenvalue is the λ sought: quadratic = v = L⁻ᵀ w.
 * @return 1, or 0 if that eigenvalue is not positive (no ellipsoid).
 */
static int LargestEigenvector(const float lower[36], const float constraint[36], float quadratic[6]) {
    float transformed[36];
    for (int column = 0; column < 6; column++) { // L⁻¹ C, column by column
        float vector[6];
        for (int i = 0; i < 6; i++) {
            vector[i] = constraint[i * 6 + column];
        }
        RumboLinearAlgebraSolveLower(lower, 6, vector);
        for (int i = 0; i < 6; i++) {
            transformed[i * 6 + column] = vector[i];
        }
    }
    for (int row = 0; row < 6; row++) { // (L⁻¹ C) L⁻ᵀ, row by row
        RumboLinearAlgebraSolveLower(lower, 6, &transformed[row * 6]);
    }
    for (int i = 0; i < 6; i++) {
        for (int j = i + 1; j < 6; j++) {
            const float mean = 0.5f * (transformed[i * 6 + j] + transformed[j * 6 + i]);
            transformed[i * 6 + j] = mean;
            transformed[j * 6 + i] = mean;
        }
    }
    float eigenvalues[6];
    float eigenvectors[36];
    RumboLinearAlgebraEigenSymmetric(transformed, 6, eigenvalues, eigenvectors);
    int best = 0;
    for (int i = 1; i < 6; i++) {
        if (eigenvalues[i] > eigenvalues[best]) {
            best = i;
        }
    }
    if ((eigenvalues[best] > 0.0f) == 0) {
        return 0;
    }
    for (int i = 0; i < 6; i++) {
        quadratic[i] = eigenvectors[i * 6 + best];
    }
    RumboLinearAlgebraSolveLowerTransposed(lower, 6, quadratic);
    return 1;
}

/**
 * @brief Li–Griffiths' ellipsoid-specific algebraic fit on centred moments: the quadric
 * coefficients p of the design vector v (pᵀ v = 0 on the surface), the quadratic ones
 * from the constrained eigenproblem, the linear ones and the constant from them (-X p).
 * @return RumboResultOk, or RumboResultNotAnEllipsoid.
 */
RumboResult RumboQuadricFitLiGriffiths(const float moments[MOMENTS], const float largestNoiseVariance, float quadric[DESIGN_TERMS]) {
    (void) largestNoiseVariance;
    ReducedScatter reduced;
    if (ReduceScatter(moments, &reduced) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    float constraint[36];
    ConstraintMatrix(constraint);
    float lower[36];
    if (FactorShifted(&reduced, constraint, lower) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    if (LargestEigenvector(lower, constraint, quadric) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    for (int i = 0; i < 4; i++) {
        float value = 0.0f;
        for (int j = 0; j < 6; j++) {
            value -= reduced.linear[j][i] * quadric[j];
        }
        quadric[6 + i] = value;
    }
    return RumboResultOk;
}

/**
 * @brief The quadric zᵀ Q z + 2 uᵀ z + d = 0 as an ellipsoid (centre and shape).
 * @return RumboResultOk, or RumboResultNotAnEllipsoid (no centre, or a degenerate level).
 */
RumboResult RumboQuadricToEllipsoid(const float quadric[DESIGN_TERMS], RumboQuadricEllipsoid *const ellipsoid) {
    const float *const p = quadric;
    float *const centre = ellipsoid->centre;
    const float quadratic[3][3] = {{p[0], p[5], p[4]}, {p[5], p[1], p[3]}, {p[4], p[3], p[2]}};
    const float negativeLinear[3] = {-p[6], -p[7], -p[8]};
    if (RumboLinearAlgebraSolve3(quadratic, negativeLinear, centre) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    float level = -p[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            level += centre[i] * quadratic[i][j] * centre[j];
        }
    }
    if ((level != 0.0f) == 0 || isfinite(level) == 0) {
        return RumboResultNotAnEllipsoid;
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            ellipsoid->shape[i][j] = quadratic[i][j] / level;
        }
    }
    return RumboResultOk;
}

//------------------------------------------------------------------------------
// End of file
