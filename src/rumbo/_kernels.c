/*
 * rumbo._kernels: the one-pass moment kernel behind rumbo.fit.accumulate, and the
 * heading kernel behind rumbo.orientation.heading.axis_heading.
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

/* ---- heading of a body axis u (rumbo.orientation.heading.axis_heading) ----------------
 * down = -a/|a|, east = (down x m/|m|)/|...|, north = east x down, heading = atan2(east.u,
 * north.u) in degrees + declination (computed without the normalisations), wrapped to
 * [0, 360) as numpy's mod does. The kernel decides only the clear cases: a sample within a
 * relative CLEAR of a degeneracy threshold of rumbo.orientation.level_frame.level_frame or
 * of the elevation limit, or nearly vertical or nearly parallel to the field (where
 * rounding, not the data, sets the heading), or whose squares could under- or overflow,
 * gets NaN and is counted; the caller then redoes the whole call with numpy (the oracle),
 * which decides such samples and names the reasons. So the two paths flag the same samples. */
#define CLEAR 1e-9
#define TINY_SQUARE 1e-100 /* |v|^2 in [TINY_SQUARE, HUGE_SQUARE]: no product below under- or overflows */
#define HUGE_SQUARE 1e100
#define MIN_SIN2 1e-12        /* field at least 1e-6 rad off gravity: east is set by the data */
#define MAX_ELEVATION 0.999999 /* axis at least 0.08 deg off vertical: its heading is set by the data */

/* atan2 without branches (so the loop vectorises): octant reduction to |z| <= tan(pi/8)...
 * Cephes' atan rational approximation (relative error ~1e-16 on [0, 0.66]). */
static inline double fast_atan2(double y, double x) {
    const double ax = fabs(x), ay = fabs(y);
    const int swap = ay > ax;
    const double hi = swap ? ay : ax, lo = swap ? ax : ay;
    const double t = lo / hi; /* in [0, 1]; NaN only for y = x = 0, a degenerate sample */
    const int big = t > 0.66;
    const double folded = (t - 1.0) / (t + 1.0); /* computed always: no branch in the loop */
    const double z = big ? folded : t;              /* |z| <= 0.66 */
    const double w = z * z;
    const double p = (((-8.750608600031904122785e-1 * w - 1.615753718733365076637e1) * w - 7.500855792314704667340e1) * w -
                      1.228866684490136173410e2) * w - 6.485021904942025371773e1;
    const double q = ((((w + 2.485846490142306297962e1) * w + 1.650270098316988542046e2) * w + 4.328810604912902668951e2) * w +
                      4.853903996359136964868e2) * w + 1.945506571482613964425e2;
    double r = z + z * w * p / q + (big ? 0.78539816339744830962 : 0.0);
    r = swap ? 1.57079632679489661923 - r : r;
    r = x < 0.0 ? 3.14159265358979323846 - r : r;
    return y < 0.0 ? -r : r; /* atan2(-0, x) and atan2(+0, x) wrap to the same heading */
}

RUMBO_CLONES
static Py_ssize_t headings(const double *a, const double *m, Py_ssize_t n, const double u[3], double declination,
                           double gravity, double tolerance, double min_sin, double max_sin, double *out) {
    Py_ssize_t bad = 0;
    const int any_gravity = gravity > 0.0;
    const double field_sin2 = min_sin * min_sin * (1.0 + CLEAR) + MIN_SIN2;
    const double elevation_sin = fmin(max_sin * (1.0 - CLEAR), MAX_ELEVATION);
    const double gravity_tolerance = tolerance - CLEAR;
    for (Py_ssize_t i = 0; i < n; i++) {
        /* Unnormalised: e' = m x a (= |a||m| sin(angle) east), n' = e' x (-a) (= |a| |e'| north);
         * atan2 is scale-invariant, so heading = atan2(|a| e'.u, n'.u) needs one square root. */
        const double ax = a[3 * i], ay = a[3 * i + 1], az = a[3 * i + 2];
        const double mx = m[3 * i], my = m[3 * i + 1], mz = m[3 * i + 2];
        const double a2 = ax * ax + ay * ay + az * az, m2 = mx * mx + my * my + mz * mz;
        const double an = sqrt(a2);
        const double ex = my * az - mz * ay, ey = mz * ax - mx * az, ez = mx * ay - my * ax; /* (-a) x m */
        const double e2 = ex * ex + ey * ey + ez * ez;
        const double n0 = ay * ez - az * ey, n1 = az * ex - ax * ez, n2 = ax * ey - ay * ex; /* e' x (-a) */
        const double east = an * (ex * u[0] + ey * u[1] + ez * u[2]), north = n0 * u[0] + n1 * u[1] + n2 * u[2];
        const double elevation = fabs(ax * u[0] + ay * u[1] + az * u[2]);
        /* every comparison is false on NaN: NaN and infinite samples are not clear */
        const int ok = (a2 >= TINY_SQUARE) & (m2 >= TINY_SQUARE) & (a2 <= HUGE_SQUARE) & (m2 <= HUGE_SQUARE) &
                       (e2 > field_sin2 * a2 * m2) & (elevation < elevation_sin * an) &
                       (!any_gravity | (fabs(an / gravity - 1.0) < gravity_tolerance));
        const double h = fast_atan2(east, north) * 57.295779513082320877 + declination;
        double wrapped = h - 360.0 * floor(h * (1.0 / 360.0)); /* np.mod's result (h is small) */
        wrapped = wrapped < 0.0 ? wrapped + 360.0 : wrapped;
        wrapped = wrapped >= 360.0 ? 0.0 : wrapped;
        out[i] = ok ? wrapped : NAN;
        bad += !ok;
    }
    return bad;
}

static int vectors_buffer(PyObject *source, Py_buffer *view, int writable) {
    const int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_ND | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(source, view, flags) < 0) return -1;
    if (view->itemsize != 8 || view->format == NULL || strcmp(view->format, "d") != 0) {
        PyBuffer_Release(view);
        PyErr_SetString(PyExc_ValueError, "headings needs C-contiguous float64 arrays");
        return -1;
    }
    return 0;
}

static PyObject *heading(PyObject *self, PyObject *args) {
    PyObject *as, *ms, *outs;
    double u[3], declination, gravity, tolerance, min_sin, max_sin;
    (void) self;
    if (!PyArg_ParseTuple(args, "OOOdddddddd", &as, &ms, &outs, &u[0], &u[1], &u[2], &declination, &gravity, &tolerance,
                          &min_sin, &max_sin))
        return NULL;
    Py_buffer a, m, out;
    if (vectors_buffer(as, &a, 0) < 0) return NULL;
    if (vectors_buffer(ms, &m, 0) < 0) {
        PyBuffer_Release(&a);
        return NULL;
    }
    if (vectors_buffer(outs, &out, 1) < 0) {
        PyBuffer_Release(&a);
        PyBuffer_Release(&m);
        return NULL;
    }
    Py_ssize_t bad = -1;
    const Py_ssize_t n = out.len / 8;
    if (a.len == 24 * n && m.len == 24 * n) {
        Py_BEGIN_ALLOW_THREADS bad = headings(a.buf, m.buf, n, u, declination, gravity, tolerance, min_sin, max_sin, out.buf);
        Py_END_ALLOW_THREADS
    }
    PyBuffer_Release(&a);
    PyBuffer_Release(&m);
    PyBuffer_Release(&out);
    if (bad < 0) {
        PyErr_SetString(PyExc_ValueError, "heading needs N x 3 inputs and an output of N");
        return NULL;
    }
    return PyLong_FromSsize_t(bad);
}

static PyMethodDef methods[] = {
    {"moments", moments, METH_VARARGS, "moments(x, sx, sy, sz, inverse_scale) -> (35 monomial sums, largest |x|)"},
    {"heading", heading, METH_VARARGS,
     "heading(a, m, out, ux, uy, uz, declination, gravity, tolerance, min_sin, max_sin) -> degenerate count"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernels", "rumbo's compiled moment kernel.", -1, methods};

PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&module); }
