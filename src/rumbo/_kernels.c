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

#define TERMS 34 /* monomials of degree 1..4; degree 0 is the count */
#define BLOCK 1024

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

static inline void add_terms(lanes *acc, lanes a, lanes b, lanes c) {
    const lanes aa = a * a, bb = b * b, cc = c * c, ab = a * b, ac = a * c, bc = b * c;
    acc[0] += a; acc[1] += b; acc[2] += c;
    acc[3] += aa; acc[4] += bb; acc[5] += cc; acc[6] += ab; acc[7] += ac; acc[8] += bc;
    acc[9] += aa * a; acc[10] += bb * b; acc[11] += cc * c; acc[12] += aa * b; acc[13] += aa * c;
    acc[14] += a * bb; acc[15] += bb * c; acc[16] += a * cc; acc[17] += b * cc; acc[18] += ab * c;
    acc[19] += aa * aa; acc[20] += bb * bb; acc[21] += cc * cc; acc[22] += aa * ab; acc[23] += aa * ac;
    acc[24] += ab * bb; acc[25] += bb * bc; acc[26] += ac * cc; acc[27] += bc * cc; acc[28] += aa * bb;
    acc[29] += aa * cc; acc[30] += bb * cc; acc[31] += aa * bc; acc[32] += ab * bc; acc[33] += ac * bc;
}

static inline double lane_max(lanes m) {
#if LANE_COUNT == 4
    double best = m[0];
    for (int k = 1; k < 4; k++) best = m[k] > best ? m[k] : best;
    return best;
#else
    return m;
#endif
}

RUMBO_CLONES
static void accumulate(const double *x, Py_ssize_t n, const double shift[3], double s, double total[TERMS], double *largest) {
    const lanes sx = (lanes){0} + shift[0], sy = (lanes){0} + shift[1], sz = (lanes){0} + shift[2];
    const lanes scale = (lanes){0} + s;
    lanes top = (lanes){0};
    Py_ssize_t i = 0;
    const Py_ssize_t whole = n - n % LANE_COUNT;
    while (i < whole) {
        lanes acc[TERMS];
        for (int k = 0; k < TERMS; k++) acc[k] = (lanes){0};
        const Py_ssize_t end = (whole - i > BLOCK) ? i + BLOCK : whole;
        for (; i < end; i += LANE_COUNT) {
            const lanes a = LOAD_LANES(x, i, 0), b = LOAD_LANES(x, i, 1), c = LOAD_LANES(x, i, 2);
            top = lanes_max_abs(lanes_max_abs(lanes_max_abs(top, a), b), c);
            add_terms(acc, (a - sx) * scale, (b - sy) * scale, (c - sz) * scale);
        }
        for (int k = 0; k < TERMS; k++) {
#if LANE_COUNT == 4
            total[k] += (acc[k][0] + acc[k][1]) + (acc[k][2] + acc[k][3]);
#else
            total[k] += acc[k];
#endif
        }
    }
    double best = lane_max(top);
    for (; i < n; i++) { /* the last n % 4 samples, one by one */
        const double a = (x[3 * i] - shift[0]) * s, b = (x[3 * i + 1] - shift[1]) * s, c = (x[3 * i + 2] - shift[2]) * s;
        for (int axis = 0; axis < 3; axis++) {
            const double m = fabs(x[3 * i + axis]);
            best = m > best ? m : best;
        }
        const double aa = a * a, bb = b * b, cc = c * c, ab = a * b, ac = a * c, bc = b * c;
        const double one[TERMS] = {a, b, c, aa, bb, cc, ab, ac, bc,
                                   aa * a, bb * b, cc * c, aa * b, aa * c, a * bb, bb * c, a * cc, b * cc, ab * c,
                                   aa * aa, bb * bb, cc * cc, aa * ab, aa * ac, ab * bb, bb * bc, ac * cc, bc * cc,
                                   aa * bb, aa * cc, bb * cc, aa * bc, ab * bc, ac * bc};
        for (int k = 0; k < TERMS; k++) total[k] += one[k];
    }
    *largest = best;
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
