/*
 * rumbo._kernels: the one-pass moment kernel behind rumbo.fit.accumulate.
 *
 * moments(buffer, sx, sy, sz, inverse_scale) reads an N x 3 C-contiguous float64 buffer
 * once and returns (sums, largest): the 35 sums of the monomials of degree 0..4 of
 * y = (x - s) * inverse_scale, in the order of rumbo.fit.accumulate.MONOMIALS, and the
 * largest |x| component. Non-finite input makes the sums non-finite (the caller then
 * reports it). The numpy version (DesignMoments.from_samples) is the test oracle.
 *
 * Four samples per step in GCC/Clang vector registers, lane sums folded into double
 * totals every BLOCK samples (short partial sums keep rounding error small on long logs).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define TERMS 34 /* monomials of degree 1..4; degree 0 is the count */
#define BLOCK 256

#if defined(__GNUC__) && defined(__x86_64__) && defined(__linux__) && !defined(__clang__) && __GNUC__ >= 12
#define RUMBO_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define RUMBO_CLONES
#endif

#if defined(__GNUC__) || defined(__clang__)
typedef double lanes __attribute__((vector_size(32)));
typedef long long masks __attribute__((vector_size(32)));
#define LOAD_LANES(x, i, axis) ((lanes){x[3 * (i) + axis], x[3 * (i) + 3 + axis], x[3 * (i) + 6 + axis], x[3 * (i) + 9 + axis]})
#define LANE_COUNT 4
static inline lanes lanes_max_abs(lanes top, lanes v) {
    const lanes magnitude = (lanes) ((masks) v & (masks){0} + 0x7fffffffffffffffLL);
    const masks larger = magnitude > top;
    return (lanes) (((masks) magnitude & larger) | ((masks) top & ~larger));
}
#else
typedef double lanes;
#define LOAD_LANES(x, i, axis) (x[3 * (i) + axis])
#define LANE_COUNT 1
static inline lanes lanes_max_abs(lanes top, lanes v) { return fabs(v) > top ? fabs(v) : top; }
#endif

#if LANE_COUNT == 4
static inline double lane_sum(lanes v) { return (v[0] + v[1]) + (v[2] + v[3]); }
static inline double lane_max(lanes m) {
    const double low = m[0] > m[1] ? m[0] : m[1], high = m[2] > m[3] ? m[2] : m[3];
    return low > high ? low : high;
}
#else
static inline double lane_sum(lanes v) { return v; }
static inline double lane_max(lanes m) { return m; }
#endif

/* Sums over one block (already shifted and scaled, zero-padded) in four passes, each with
 * few enough accumulators to stay in registers (one pass over all 34 would spill them). */
#define PASS(first, count, ...)                                                    \
    do {                                                                           \
        lanes acc[count];                                                          \
        for (int k = 0; k < count; k++) acc[k] = (lanes){0};                       \
        for (int j = 0; j < steps; j++) {                                          \
            const lanes a = ya[j], b = yb[j], c = yc[j];                           \
            const lanes terms[count] = {__VA_ARGS__};                              \
            for (int k = 0; k < count; k++) acc[k] += terms[k];                    \
        }                                                                          \
        for (int k = 0; k < count; k++) total[first + k] += lane_sum(acc[k]);      \
    } while (0)

static inline void block_sums(const lanes *ya, const lanes *yb, const lanes *yc, int steps, double total[TERMS]) {
    PASS(0, 9, a, b, c, a * a, b * b, c * c, a * b, a * c, b * c);
    PASS(9, 10, a * a * a, b * b * b, c * c * c, a * a * b, a * a * c, a * b * b, b * b * c, a * c * c, b * c * c,
         a * b * c);
    PASS(19, 8, (a * a) * (a * a), (b * b) * (b * b), (c * c) * (c * c), (a * a) * (a * b), (a * a) * (a * c),
         (a * b) * (b * b), (b * b) * (b * c), (a * c) * (c * c));
    PASS(27, 7, (b * c) * (c * c), (a * a) * (b * b), (a * a) * (c * c), (b * b) * (c * c), (a * a) * (b * c),
         (a * b) * (b * c), (a * c) * (b * c));
}

#define STEPS (BLOCK / LANE_COUNT)

RUMBO_CLONES
static void accumulate(const double *x, Py_ssize_t n, const double shift[3], double s, double total[TERMS], double *largest) {
    lanes ya[STEPS], yb[STEPS], yc[STEPS];
    lanes top = (lanes){0};
    for (Py_ssize_t start = 0; start < n; start += BLOCK) {
        const Py_ssize_t count = (n - start < BLOCK) ? n - start : BLOCK;
        const Py_ssize_t whole = count - count % LANE_COUNT;
        const double *block = x + 3 * start;
        int j = 0;
        for (Py_ssize_t i = 0; i < whole; i += LANE_COUNT, j++) {
            const lanes a = LOAD_LANES(block, i, 0), b = LOAD_LANES(block, i, 1), c = LOAD_LANES(block, i, 2);
            top = lanes_max_abs(lanes_max_abs(lanes_max_abs(top, a), b), c);
            ya[j] = (a - shift[0]) * s;
            yb[j] = (b - shift[1]) * s;
            yc[j] = (c - shift[2]) * s;
        }
        if (whole < count) { /* the last samples, zero-padded: zeros add nothing to any sum */
            double pad[3][LANE_COUNT] = {{0.0}};
            for (Py_ssize_t i = whole; i < count; i++) {
                for (int axis = 0; axis < 3; axis++) {
                    const double value = block[3 * i + axis];
                    pad[axis][i - whole] = (value - shift[axis]) * s;
                    top = lanes_max_abs(top, (lanes){0} + value);
                }
            }
            lanes padded[3];
            memcpy(padded, pad, sizeof padded);
            ya[j] = padded[0];
            yb[j] = padded[1];
            yc[j] = padded[2];
            j++;
        }
        block_sums(ya, yb, yc, j, total);
    }
    *largest = lane_max(top);
}

static PyObject *moments(PyObject *self, PyObject *args) {
    PyObject *source;
    double shift[3], s;
    (void) self;
    if (!PyArg_ParseTuple(args, "Odddd", &source, &shift[0], &shift[1], &shift[2], &s)) return NULL;
    Py_buffer view;
    if (PyObject_GetBuffer(source, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_ND) < 0) return NULL;
    if (view.itemsize != 8 || view.format == NULL || strcmp(view.format, "d") != 0 || view.ndim != 2 ||
        view.shape[1] != 3) {
        PyBuffer_Release(&view);
        PyErr_SetString(PyExc_ValueError, "moments needs a C-contiguous float64 array of shape (N, 3)");
        return NULL;
    }
    const Py_ssize_t n = view.shape[0];
    double total[TERMS] = {0.0};
    double largest = 0.0;
    Py_BEGIN_ALLOW_THREADS accumulate((const double *) view.buf, n, shift, s, total, &largest);
    Py_END_ALLOW_THREADS PyBuffer_Release(&view);
    PyObject *sums = PyTuple_New(TERMS + 1);
    if (sums == NULL) return NULL;
    PyTuple_SET_ITEM(sums, 0, PyFloat_FromDouble((double) n));
    for (int k = 0; k < TERMS; k++) PyTuple_SET_ITEM(sums, k + 1, PyFloat_FromDouble(total[k]));
    return Py_BuildValue("(Nd)", sums, largest);
}

static PyMethodDef methods[] = {
    {"moments", moments, METH_VARARGS, "moments(x, sx, sy, sz, inverse_scale) -> (35 monomial sums, largest |x|)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernels", "rumbo's compiled moment kernel.", -1, methods};

PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&module); }
