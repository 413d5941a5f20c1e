/*
 * Compiled kernels for the 1 kHz arm limiter.
 *
 * Each kernel is the exact arithmetic of a NumPy reference in the package (named in its
 * docstring); tests run both on the same inputs and compare. They exist because the 1 kHz tick
 * is made of many tiny array operations, each of which costs NumPy a microsecond or more of call
 * overhead: here one call does the whole step. Arrays are read in place (float64, any strides),
 * so NumPy views and Pinocchio's arrays go in without copies.
 *
 * No kernel allocates on the heap or keeps state: buffers passed as "out" are written in place.
 */
#define PY_SSIZE_T_CLEAN
#define NPY_NO_DEPRECATED_API NPY_2_0_API_VERSION
#include <Python.h>
#include <numpy/arrayobject.h>
#include <math.h>
#include <string.h>

#define MAXN 6       /* the square-Jacobian kernels handle up to 6 arm joints */
#define MAXROWS 4096 /* rows of a stance's base set the kernels take; more: the NumPy code */

typedef struct {
    const char *buf;
    Py_ssize_t n0, n1, s0, s1;
} Arr;

/* Bind `obj` as a float64 (or bool, fmt '?') array of `ndim` dims; n0/n1 < 0: any size. The
 * array is borrowed: the caller's arguments keep it alive for the call. NumPy's own accessors
 * instead of the buffer protocol: a buffer export costs about 500 instructions an array. */
static int bind(PyObject *obj, Arr *a, const char *name, int ndim, Py_ssize_t n0, Py_ssize_t n1,
                int writable, char fmt)
{
    if (!PyArray_Check(obj)) {
        PyErr_Format(PyExc_TypeError, "%s: expected a%s array", name,
                     writable ? " writable" : "n");
        return -1;
    }
    PyArrayObject *arr = (PyArrayObject *)obj;
    if (PyArray_TYPE(arr) != (fmt == '?' ? NPY_BOOL : NPY_DOUBLE) || !PyArray_ISNOTSWAPPED(arr) ||
        !PyArray_ISALIGNED(arr)) {
        PyErr_Format(PyExc_TypeError, "%s: expected %s items", name,
                     fmt == '?' ? "bool" : "float64");
        return -1;
    }
    if (writable && !PyArray_ISWRITEABLE(arr)) {
        PyErr_Format(PyExc_TypeError, "%s: expected a writable array", name);
        return -1;
    }
    if (PyArray_NDIM(arr) != ndim) {
        PyErr_Format(PyExc_ValueError, "%s: expected %d dimensions, got %d", name, ndim,
                     PyArray_NDIM(arr));
        return -1;
    }
    const npy_intp *shape = PyArray_DIMS(arr), *strides = PyArray_STRIDES(arr);
    a->buf = PyArray_BYTES(arr);
    a->n0 = shape[0];
    a->s0 = strides[0];
    a->n1 = ndim == 2 ? shape[1] : 1;
    a->s1 = ndim == 2 ? strides[1] : 0;
    if ((n0 >= 0 && a->n0 != n0) || (ndim == 2 && n1 >= 0 && a->n1 != n1)) {
        PyErr_Format(PyExc_ValueError, "%s: wrong shape", name);
        return -1;
    }
    return 0;
}

#define A1(a, i) (*(double *)((a).buf + (i) * (a).s0))
#define A2(a, i, j) (*(double *)((a).buf + (i) * (a).s0 + (j) * (a).s1))
#define B1(a, i) (*(unsigned char *)((a).buf + (i) * (a).s0))

static int get_double(PyObject *o, double *x, const char *name)
{
    *x = PyFloat_AsDouble(o);
    if (*x == -1.0 && PyErr_Occurred()) {
        PyErr_Format(PyExc_TypeError, "%s: expected a float", name);
        return -1;
    }
    return 0;
}

static int get_index(PyObject *o, Py_ssize_t *x, const char *name)
{
    *x = PyNumber_AsSsize_t(o, PyExc_OverflowError); /* any integer, numpy ones included */
    if (*x == -1 && PyErr_Occurred()) {
        PyErr_Format(PyExc_TypeError, "%s: expected an int", name);
        return -1;
    }
    return 0;
}

#define CHECK_NARGS(fn, k)                                                                  \
    if (nargs != (k)) {                                                                     \
        PyErr_Format(PyExc_TypeError, fn "() takes %d arguments (%zd given)", (k), nargs);  \
        return NULL;                                                                        \
    }

/* ---------------------------------------------------------------------------------------- */

PyDoc_STRVAR(tick_input_ok_doc,
"tick_input_ok(bounds, q, dq, request, measured) -> bool\n\n"
"True iff every |x| <= bound over the concatenation (q, dq, request, measured) (NaN fails)\n"
"and the base quaternion q[3:7] has |q|^2 within 1e-3 of 1. Reference: ArmController's\n"
"NumPy input check.");

static PyObject *tick_input_ok(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("tick_input_ok", 5);
    Arr a[5];
    const char *names[5] = {"bounds", "q", "dq", "request", "measured"};
    Py_ssize_t total = 0;
    for (int i = 1; i < 5; i++) {
        if (bind(args[i], &a[i], names[i], 1, -1, -1, 0, 'd') < 0) {
            return NULL;
        }
        total += a[i].n0;
    }
    if (bind(args[0], &a[0], names[0], 1, total, -1, 0, 'd') < 0 || a[1].n0 < 7) {
        if (!PyErr_Occurred()) {
            PyErr_SetString(PyExc_ValueError, "q: expected at least 7 entries");
        }
        return NULL;
    }
    int ok = 1;
    Py_ssize_t k = 0;
    for (int i = 1; i < 5 && ok; i++) {
        for (Py_ssize_t j = 0; j < a[i].n0; j++, k++) {
            double x = fabs(A1(a[i], j));
            if (!(x <= A1(a[0], k))) {
                ok = 0;
                break;
            }
        }
    }
    if (ok) {
        double n2 = 0.0;
        for (int j = 3; j < 7; j++) {
            double x = A1(a[1], j);
            n2 += x * x;
        }
        ok = fabs(n2 - 1.0) < 1e-3;
    }
    return PyBool_FromLong(ok);
}

/* ---------------------------------------------------------------------------------------- */

/* Arm row i of M (read from the upper triangle, so a crba that fills only that one is fine). */
static inline double m_at(const Arr *M, Py_ssize_t r, Py_ssize_t j)
{
    return j < r ? A2(*M, j, r) : A2(*M, r, j);
}

/* args: M, n, dq, lo, then the state M_prev (n_arm, nv), n_prev (n_arm,), dq_prev (nv,) at
 * state_at..state_at+2. Binds a[0..2] and a[3..5]; returns n_arm, or -1. */
static Py_ssize_t bind_momentum(PyObject *const *args, Arr *a, Py_ssize_t *lo, int state_at)
{
    if (bind(args[2], &a[2], "dq", 1, -1, -1, 0, 'd') < 0 ||
        bind(args[state_at + 1], &a[4], "n_prev", 1, -1, -1, 1, 'd') < 0) {
        return -1;
    }
    Py_ssize_t nv = a[2].n0, n = a[4].n0;
    if (bind(args[0], &a[0], "M", 2, nv, nv, 0, 'd') < 0 ||
        bind(args[1], &a[1], "n", 1, nv, -1, 0, 'd') < 0 || get_index(args[3], lo, "lo") < 0 ||
        bind(args[state_at], &a[3], "M_prev", 2, n, nv, 1, 'd') < 0 ||
        bind(args[state_at + 2], &a[5], "dq_prev", 1, nv, -1, 1, 'd') < 0) {
        return -1;
    }
    if (*lo < 0 || *lo + n > nv) {
        PyErr_SetString(PyExc_ValueError, "lo: the arm rows lo..lo+n must lie inside nv");
        return -1;
    }
    return n;
}

/* Keep this sample's arm rows of M and n, and dq, as the previous sample. */
static void momentum_store(Arr *a, Py_ssize_t lo, Py_ssize_t n)
{
    Py_ssize_t nv = a[2].n0;
    for (Py_ssize_t i = 0; i < n; i++) {
        for (Py_ssize_t j = 0; j < nv; j++) {
            A2(a[3], i, j) = m_at(&a[0], lo + i, j);
        }
        A1(a[4], i) = A1(a[1], lo + i);
    }
    for (Py_ssize_t j = 0; j < nv; j++) {
        A1(a[5], j) = A1(a[2], j);
    }
}

PyDoc_STRVAR(momentum_reset_doc,
"momentum_reset(M, n, dq, lo, M_prev, n_prev, dq_prev) -> None\n\n"
"Stores the arm rows lo..lo+n_arm of M [kg m^2] and of n = C dq + g [N m], and dq, as the\n"
"previous sample. Reference: MomentumObserver._reset.");

static PyObject *momentum_reset(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("momentum_reset", 7);
    Arr a[6] = {0};
    Py_ssize_t lo;
    Py_ssize_t n = bind_momentum(args, a, &lo, 4);
    if (n >= 0) {
        momentum_store(a, lo, n);
    }
    if (n < 0) {
        return NULL;
    }
    Py_RETURN_NONE;
}

PyDoc_STRVAR(momentum_step_doc,
"momentum_step(M, n, dq, lo, tau, dt, gain, M_prev, n_prev, dq_prev, r) -> None\n\n"
"One step of the momentum observer on the arm rows lo..lo+n_arm, in place:\n"
"tau_ext = (M + M_prev)/2 (dq - dq_prev)/dt + (n + n_prev)/2 - tau and\n"
"r += (1 - exp(-gain dt)) (tau_ext - r); then this sample becomes the previous one.\n"
"Reference: MomentumObserver._update.");

static PyObject *momentum_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("momentum_step", 11);
    Arr a[9] = {0}; /* M, n, dq, M_prev, n_prev, dq_prev, tau, gain, r */
    Py_ssize_t lo;
    double dt;
    Py_ssize_t n = bind_momentum(args, a, &lo, 7);
    if (n < 0 || bind(args[4], &a[6], "tau", 1, n, -1, 0, 'd') < 0 ||
        get_double(args[5], &dt, "dt") < 0 || bind(args[6], &a[7], "gain", 1, n, -1, 0, 'd') < 0 ||
        bind(args[10], &a[8], "r", 1, n, -1, 1, 'd') < 0) {
        return NULL;
    }
    Py_ssize_t nv = a[2].n0;
    for (Py_ssize_t i = 0; i < n; i++) {
        double acc = 0.0;
        for (Py_ssize_t j = 0; j < nv; j++) {
            acc += (m_at(&a[0], lo + i, j) + A2(a[3], i, j)) * (A1(a[2], j) - A1(a[5], j));
        }
        double tau_ext =
            0.5 * acc / dt + 0.5 * (A1(a[1], lo + i) + A1(a[4], i)) - A1(a[6], i);
        double alpha = 1.0 - exp(-A1(a[7], i) * dt);
        A1(a[8], i) += alpha * (tau_ext - A1(a[8], i));
    }
    momentum_store(a, lo, n);
    Py_RETURN_NONE;
}

/* ---------------------------------------------------------------------------------------- */

PyDoc_STRVAR(latch_update_doc,
"latch_update(tau_fil, contact_on, contact_off, collision, latched) -> int\n\n"
"Per-joint hysteresis latches, in place: a set latch stays set while |tau_fil| >= contact_off,\n"
"a clear one sets when |tau_fil| > contact_on; a non-finite entry counts as above every level.\n"
"collision may be None. Returns bit flags: 1 some latch is set, 2 some finite |tau_fil| is above\n"
"its collision level, 4 every entry was finite. Reference: ContactDetector.update.");

static PyObject *latch_update(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("latch_update", 5);
    Arr a[5] = {0};
    if (bind(args[0], &a[0], "tau_fil", 1, -1, -1, 0, 'd') < 0) {
        return NULL;
    }
    Py_ssize_t n = a[0].n0;
    int has_collision = args[3] != Py_None;
    if (bind(args[1], &a[1], "contact_on", 1, n, -1, 0, 'd') < 0 ||
        bind(args[2], &a[2], "contact_off", 1, n, -1, 0, 'd') < 0 ||
        (has_collision && bind(args[3], &a[3], "collision", 1, n, -1, 0, 'd') < 0) ||
        bind(args[4], &a[4], "latched", 1, n, -1, 1, '?') < 0) {
        return NULL;
    }
    long flags = 4;
    for (Py_ssize_t i = 0; i < n; i++) {
        double x = A1(a[0], i);
        int finite = isfinite(x);
        double mag = finite ? fabs(x) : INFINITY;
        if (!finite) {
            flags &= ~4L;
        }
        unsigned char set = B1(a[4], i) ? (mag >= A1(a[2], i)) : (mag > A1(a[1], i));
        B1(a[4], i) = set;
        if (set) {
            flags |= 1;
        }
        if (has_collision && finite && mag > A1(a[3], i)) {
            flags |= 2;
        }
    }
    return PyLong_FromLong(flags);
}

/* ---------------------------------------------------------------------------------------- */

/* Inverse of the n x n matrix T (row-major, T[i*n+j]) by LU with partial pivoting.
 * Returns 0, or -1 when a pivot is exactly zero. */
static int invert(double *T, int n, double *Tinv)
{
    int piv[MAXN];
    for (int i = 0; i < n; i++) {
        piv[i] = i;
    }
    for (int k = 0; k < n; k++) {
        int best = k;
        double big = fabs(T[k * n + k]);
        for (int i = k + 1; i < n; i++) {
            if (fabs(T[i * n + k]) > big) {
                big = fabs(T[i * n + k]);
                best = i;
            }
        }
        if (big == 0.0) {
            return -1;
        }
        if (best != k) {
            for (int j = 0; j < n; j++) {
                double t = T[k * n + j];
                T[k * n + j] = T[best * n + j];
                T[best * n + j] = t;
            }
            int t = piv[k];
            piv[k] = piv[best];
            piv[best] = t;
        }
        for (int i = k + 1; i < n; i++) {
            double f = T[i * n + k] / T[k * n + k];
            T[i * n + k] = f;
            for (int j = k + 1; j < n; j++) {
                T[i * n + j] -= f * T[k * n + j];
            }
        }
    }
    for (int c = 0; c < n; c++) { /* column c of the inverse: solve T x = e_c */
        double x[MAXN];
        for (int i = 0; i < n; i++) {
            double s = piv[i] == c ? 1.0 : 0.0;
            for (int j = 0; j < i; j++) {
                s -= T[i * n + j] * x[j];
            }
            x[i] = s;
        }
        for (int i = n - 1; i >= 0; i--) {
            double s = x[i];
            for (int j = i + 1; j < n; j++) {
                s -= T[i * n + j] * x[j];
            }
            x[i] = s / T[i * n + i];
        }
        for (int i = 0; i < n; i++) {
            Tinv[i * n + c] = x[i];
        }
    }
    return 0;
}

/* The pose-dependent part of the model rows, shared by task_limit and torque_rows. */
typedef struct {
    Arr H, h, sign, J, ee, com, ref, mg, g;
    Py_ssize_t m, n;
    double SN[6 * MAXN]; /* S(p_e - o) N, (6, n) row-major */
    double wg[6];        /* gravity wrench about the reference [N, N m] */
} Pose;

/* args: H, h, sign, J, ee_point, com, reference, mg, g. Returns 1 ok, 0 when J^T is
 * singular or its inverse exceeds 1e6 (the NumPy path's pseudo-inverse takes over), -1 error. */
static int pose_bind(PyObject *const *args, Pose *P, int transposed)
{
    if (transposed) { /* H^T, (6, m): rows in the inner loops vectorise */
        if (bind(args[0], &P->H, "Ht", 2, 6, -1, 0, 'd') < 0) {
            return -1;
        }
        P->m = P->H.n1;
        if (P->H.s1 != 8 || P->H.s0 != 8 * P->m || P->m > MAXROWS) {
            PyErr_SetString(PyExc_ValueError,
                            "Ht: expected a C-contiguous (6, m) array, m <= 4096");
            return -1;
        }
    } else {
        if (bind(args[0], &P->H, "H", 2, -1, 6, 0, 'd') < 0) {
            return -1;
        }
        P->m = P->H.n0;
    }
    if (bind(args[8], &P->g, "g", 1, -1, -1, 0, 'd') < 0) {
        return -1;
    }
    P->n = P->g.n0;
    if (P->n != 6) {
        PyErr_SetString(PyExc_ValueError, "g: the compiled rows need exactly 6 arm joints");
        return -1;
    }
    if (bind(args[1], &P->h, "h", 1, P->m, -1, 0, 'd') < 0 ||
        bind(args[2], &P->sign, "sign", 1, P->m, -1, 0, 'd') < 0 ||
        (transposed && (P->h.s0 != 8 || P->sign.s0 != 8) &&
         (PyErr_SetString(PyExc_ValueError, "h, sign: expected contiguous arrays"), 1)) ||
        bind(args[3], &P->J, "J", 2, 6, 6, 0, 'd') < 0 ||
        bind(args[4], &P->ee, "ee_point", 1, 3, -1, 0, 'd') < 0 ||
        bind(args[5], &P->com, "com", 1, 3, -1, 0, 'd') < 0 ||
        bind(args[6], &P->ref, "reference", 1, 3, -1, 0, 'd') < 0 ||
        bind(args[7], &P->mg, "mg", 1, 3, -1, 0, 'd') < 0) {
        return -1;
    }
    int n = (int)P->n;
    double T[6 * MAXN], N[6 * MAXN];
    for (int i = 0; i < n; i++) { /* T = J^T, arm columns */
        for (int j = 0; j < 6; j++) {
            T[i * 6 + j] = A2(P->J, j, i);
        }
    }
    if (invert(T, 6, N) < 0) {
        return 0;
    }
    double big = 0.0;
    for (int k = 0; k < 36; k++) {
        big = fmax(big, fabs(N[k]));
    }
    if (!(big < 1e6)) {
        return 0;
    }
    double r[3], c[3], mg[3];
    for (int k = 0; k < 3; k++) {
        r[k] = A1(P->ee, k) - A1(P->ref, k);
        c[k] = A1(P->com, k) - A1(P->ref, k);
        mg[k] = A1(P->mg, k);
    }
    /* S(r) [f; n] = [f; n + r x f] applied to each column of N */
    for (int j = 0; j < n; j++) {
        double f0 = N[0 * 6 + j], f1 = N[1 * 6 + j], f2 = N[2 * 6 + j];
        P->SN[0 * 6 + j] = f0;
        P->SN[1 * 6 + j] = f1;
        P->SN[2 * 6 + j] = f2;
        P->SN[3 * 6 + j] = N[3 * 6 + j] + r[1] * f2 - r[2] * f1;
        P->SN[4 * 6 + j] = N[4 * 6 + j] + r[2] * f0 - r[0] * f2;
        P->SN[5 * 6 + j] = N[5 * 6 + j] + r[0] * f1 - r[1] * f0;
    }
    P->wg[0] = mg[0];
    P->wg[1] = mg[1];
    P->wg[2] = mg[2];
    P->wg[3] = c[1] * mg[2] - c[2] * mg[1];
    P->wg[4] = c[2] * mg[0] - c[0] * mg[2];
    P->wg[5] = c[0] * mg[1] - c[1] * mg[0];
    return 1;
}

/* Per row of the model: its value along d (ad), its slack at g and its squared norm
 * |H_i S N|^2. The loop runs over the rows of H^T's six columns, independent iterations that
 * the compiler vectorises; built twice, for AVX2 with FMA and for any x86-64, the loader picks
 * the one this CPU runs (GCC function multiversioning). */
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("arch=haswell", "default")))
#endif
static void task_rows(const double *Ht, const double *hoff, const double *sign, Py_ssize_t m,
                      const double *SN, const double *u, const double *wg, double fraction,
                      double *restrict ad, double *restrict slack, double *restrict norm)
{
    const double *restrict H0 = Ht, *restrict H1 = Ht + m, *restrict H2 = Ht + 2 * m,
                           *restrict H3 = Ht + 3 * m, *restrict H4 = Ht + 4 * m,
                           *restrict H5 = Ht + 5 * m;
    for (Py_ssize_t i = 0; i < m; i++) {
        const double x0 = H0[i], x1 = H1[i], x2 = H2[i], x3 = H3[i], x4 = H4[i], x5 = H5[i];
        double nn = 0.0;
        for (int j = 0; j < 6; j++) {
            const double c = x0 * SN[j] + x1 * SN[6 + j] + x2 * SN[12 + j] + x3 * SN[18 + j] +
                             x4 * SN[24 + j] + x5 * SN[30 + j];
            nn += c * c;
        }
        ad[i] = x0 * u[0] + x1 * u[1] + x2 * u[2] + x3 * u[3] + x4 * u[4] + x5 * u[5];
        const double pg =
            x0 * wg[0] + x1 * wg[1] + x2 * wg[2] + x3 * wg[3] + x4 * wg[4] + x5 * wg[5];
        slack[i] = fraction * (hoff[i] + sign[i] * pg);
        norm[i] = nn;
    }
}

PyDoc_STRVAR(task_limit_doc,
"task_limit(Ht, h, sign, J, ee_point, com, reference, mg, g, request, limits, fraction, tau)\n"
"    -> (s, margin, g_inside) or None\n\n"
"The task-preserving limit tau = g + s (request - g) on the rows H S(p_e - o) N of the model\n"
"(Ht = H^T, C-contiguous (6, m)),\n"
"N = (J^T)^-1 with J the (6, 6) end-effector point Jacobian (arm columns, world axes), and on\n"
"the actuator limits; writes tau. margin is the largest violation in unit-row form [N m].\n"
"None when J^T is singular or ill-conditioned. Reference: TorqueRows.task_limit.");

static PyObject *task_limit(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("task_limit", 13);
    Pose P;
    memset(&P, 0, sizeof P);
    Arr x[3] = {0}; /* request, limits, tau */
    double fraction;
    int st = pose_bind(args, &P, 1);
    if (st < 0 || bind(args[9], &x[0], "request", 1, 6, -1, 0, 'd') < 0 ||
        bind(args[10], &x[1], "limits", 1, 6, -1, 0, 'd') < 0 ||
        get_double(args[11], &fraction, "fraction") < 0 ||
        bind(args[12], &x[2], "tau", 1, 6, -1, 1, 'd') < 0) {
        return NULL;
    }
    if (st == 0) {
        Py_RETURN_NONE;
    }
    const int n = 6;
    double d[6], u[6];
    for (int j = 0; j < n; j++) {
        d[j] = A1(x[0], j) - A1(P.g, j);
    }
    for (int i = 0; i < 6; i++) {
        double s = 0.0;
        for (int j = 0; j < n; j++) {
            s += P.SN[i * 6 + j] * d[j];
        }
        u[i] = s;
    }
    static double ad[MAXROWS], slack[MAXROWS], norm[MAXROWS];
    const Py_ssize_t m = P.m;
    task_rows((const double *)P.H.buf, (const double *)P.h.buf, (const double *)P.sign.buf, m,
              P.SN, u, P.wg, fraction, ad, slack, norm);
    double s = 1.0, min_slack = INFINITY;
    for (Py_ssize_t i = 0; i < m; i++) {
        const double sl = slack[i], a = ad[i];
        min_slack = sl < min_slack ? sl : min_slack;
        if (a > 1e-15 && sl < s * a) {
            s = sl / a;
        }
    }
    int g_inside = min_slack >= 0.0;
    for (int j = 0; j < n; j++) {
        double lim = A1(x[1], j), g = A1(P.g, j);
        if (!(fabs(g) <= lim)) {
            g_inside = 0;
        }
        if (d[j] > 1e-15) {
            s = fmin(s, (lim - g) / d[j]);
        } else if (d[j] < -1e-15) {
            s = fmin(s, (-lim - g) / d[j]);
        }
    }
    s = fmax(0.0, s);
    double margin = -INFINITY;
    for (int j = 0; j < n; j++) {
        double t = A1(P.g, j) + s * d[j];
        A1(x[2], j) = t;
        margin = fmax(margin, fabs(t) - A1(x[1], j));
    }
    for (Py_ssize_t i = 0; i < m; i++) {
        const double q = norm[i];
        const double v = (s * ad[i] - slack[i]) / (q > 1e-24 ? sqrt(q) : 1e-12);
        margin = v > margin ? v : margin;
    }
    return Py_BuildValue("(ddO)", s, margin, g_inside ? Py_True : Py_False);
}

PyDoc_STRVAR(torque_rows_doc,
"torque_rows(H, h, sign, J, ee_point, com, reference, mg, g, fraction, A, b, N) -> float | None\n\n"
"Writes the base rows of the model at this pose into the first m rows of A (unit rows) and b,\n"
"scaled by fraction about g, and the wrench map N = (J^T)^-1 into N; returns max(A g - b) over\n"
"all rows of A (> 0: g(q) is outside). None (nothing written) when J^T is singular or\n"
"ill-conditioned. Reference: TorqueRows.update.");

static PyObject *torque_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("torque_rows", 13);
    Pose P;
    memset(&P, 0, sizeof P);
    Arr x[3] = {0}; /* A, b, N */
    double fraction;
    int st = pose_bind(args, &P, 0);
    if (st < 0 || get_double(args[9], &fraction, "fraction") < 0 ||
        bind(args[10], &x[0], "A", 2, -1, 6, 1, 'd') < 0 ||
        bind(args[11], &x[1], "b", 1, x[0].n0, -1, 1, 'd') < 0 ||
        bind(args[12], &x[2], "N", 2, 6, 6, 1, 'd') < 0) {
        return NULL;
    }
    if (x[0].n0 < P.m) {
        PyErr_SetString(PyExc_ValueError, "A: fewer rows than H");
        return NULL;
    }
    if (st == 0) {
        Py_RETURN_NONE;
    }
    double g_margin = -INFINITY;
    for (Py_ssize_t i = 0; i < P.m; i++) {
        double row[6], pg = 0.0, ag = 0.0, nn = 0.0;
        for (int j = 0; j < 6; j++) {
            double s = 0.0;
            for (int k = 0; k < 6; k++) {
                s += A2(P.H, i, k) * P.SN[k * 6 + j];
            }
            row[j] = s;
            nn += s * s;
            ag += s * A1(P.g, j);
        }
        for (int k = 0; k < 6; k++) {
            pg += A2(P.H, i, k) * P.wg[k];
        }
        double norm = sqrt(nn);
        double inv = norm < 1e-12 ? 1.0 : 1.0 / norm;
        for (int j = 0; j < 6; j++) {
            A2(x[0], i, j) = row[j] * inv;
        }
        double slack = fraction * (A1(P.h, i) + A1(P.sign, i) * pg);
        A1(x[1], i) = (ag + slack) * inv;
        g_margin = fmax(g_margin, -slack * inv); /* (A g - b)_i */
    }
    for (Py_ssize_t i = P.m; i < x[0].n0; i++) { /* the actuator rows, as given */
        double v = -A1(x[1], i);
        for (int j = 0; j < 6; j++) {
            v += A2(x[0], i, j) * A1(P.g, j);
        }
        g_margin = fmax(g_margin, v);
    }
    /* N itself: undo S on the moment rows */
    double r[3];
    for (int k = 0; k < 3; k++) {
        r[k] = A1(P.ee, k) - A1(P.ref, k);
    }
    for (int j = 0; j < 6; j++) {
        double f0 = P.SN[0 * 6 + j], f1 = P.SN[1 * 6 + j], f2 = P.SN[2 * 6 + j];
        A2(x[2], 0, j) = f0;
        A2(x[2], 1, j) = f1;
        A2(x[2], 2, j) = f2;
        A2(x[2], 3, j) = P.SN[3 * 6 + j] - (r[1] * f2 - r[2] * f1);
        A2(x[2], 4, j) = P.SN[4 * 6 + j] - (r[2] * f0 - r[0] * f2);
        A2(x[2], 5, j) = P.SN[5 * 6 + j] - (r[0] * f1 - r[1] * f0);
    }
    return PyFloat_FromDouble(g_margin);
}

/* ---------------------------------------------------------------------------------------- */

PyDoc_STRVAR(free_motion_limit_doc,
"free_motion_limit(M, n, Ag, dAg, dq, lo, com, reference, mg, Hc, hc, request, fraction, tau)\n"
"    -> (scale, feasible) or None\n\n"
"The free-motion limit [0054] on the arm rows lo..lo+n_arm: with base and legs held still the\n"
"arm accelerates by M_aa^-1 (request - b_a), b_a = n[arm] (n = C dq + g), and the contact wrench\n"
"about the centre of gravity is dAg dq - [mg; 0] plus Ag_a M_aa^-1 (request - b_a). Moved to the\n"
"reference point, it must satisfy the contact rows Hc w <= hc; the request is scaled about b_a\n"
"until it does, using `fraction` of the slack. Writes tau; feasible is False (tau = b_a) when\n"
"even b_a leaves the set. None when M_aa is singular. M is read from its upper triangle.\n"
"Reference: FreeMotionLimiter.limit.");

static PyObject *free_motion_limit(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("free_motion_limit", 14);
    Arr a[13] = {0};
    Py_ssize_t lo;
    double fraction;
    /* M, n, Ag, dAg, dq, com, reference, mg, Hc, hc, request, tau */
    if (bind(args[4], &a[4], "dq", 1, -1, -1, 0, 'd') < 0 ||
        bind(args[11], &a[10], "request", 1, -1, -1, 0, 'd') < 0) {
        return NULL;
    }
    Py_ssize_t nv = a[4].n0, n = a[10].n0;
    if (n < 1 || n > MAXN) {
        PyErr_SetString(PyExc_ValueError, "request: 1 to 6 arm joints");
        return NULL;
    }
    if (bind(args[0], &a[0], "M", 2, nv, nv, 0, 'd') < 0 ||
        bind(args[1], &a[1], "n", 1, nv, -1, 0, 'd') < 0 ||
        bind(args[2], &a[2], "Ag", 2, 6, nv, 0, 'd') < 0 ||
        bind(args[3], &a[3], "dAg", 2, 6, nv, 0, 'd') < 0 || get_index(args[5], &lo, "lo") < 0 ||
        bind(args[6], &a[5], "com", 1, 3, -1, 0, 'd') < 0 ||
        bind(args[7], &a[6], "reference", 1, 3, -1, 0, 'd') < 0 ||
        bind(args[8], &a[7], "mg", 1, 3, -1, 0, 'd') < 0 ||
        bind(args[9], &a[8], "Hc", 2, -1, 6, 0, 'd') < 0 ||
        bind(args[10], &a[9], "hc", 1, a[8].n0, -1, 0, 'd') < 0 ||
        get_double(args[12], &fraction, "fraction") < 0 ||
        bind(args[13], &a[11], "tau", 1, n, -1, 1, 'd') < 0) {
        return NULL;
    }
    if (lo < 0 || lo + n > nv) {
        PyErr_SetString(PyExc_ValueError, "lo: the arm rows lo..lo+n must lie inside nv");
        return NULL;
    }
    int nn = (int)n;
    double T[MAXN * MAXN], Tinv[MAXN * MAXN], b[MAXN], d[MAXN], x[MAXN];
    for (int i = 0; i < nn; i++) {
        for (int j = 0; j < nn; j++) {
            T[i * nn + j] = m_at(&a[0], lo + i, lo + j);
        }
        b[i] = A1(a[1], lo + i);
        d[i] = A1(a[10], i) - b[i];
    }
    if (invert(T, nn, Tinv) < 0) {
        Py_RETURN_NONE;
    }
    for (int i = 0; i < nn; i++) { /* the arm's accelerations */
        double acc = 0.0;
        for (int j = 0; j < nn; j++) {
            acc += Tinv[i * nn + j] * d[j];
        }
        x[i] = acc;
    }
    double w0[6], w1[6]; /* contact wrench about the CoM at b_a, and its change along d */
    for (int r = 0; r < 6; r++) {
        double s0 = 0.0, s1 = 0.0;
        for (Py_ssize_t j = 0; j < nv; j++) {
            s0 += A2(a[3], r, j) * A1(a[4], j);
        }
        for (int j = 0; j < nn; j++) {
            s1 += A2(a[2], r, lo + j) * x[j];
        }
        w0[r] = s0 - (r < 3 ? A1(a[7], r) : 0.0);
        w1[r] = s1;
    }
    double c[3], u0[6], u1[6];
    for (int k = 0; k < 3; k++) {
        c[k] = A1(a[5], k) - A1(a[6], k);
    }
    double *ws[2] = {w0, w1}, *us[2] = {u0, u1};
    for (int t = 0; t < 2; t++) { /* S(c - o) w = [f; n + (c - o) x f] */
        double *w = ws[t], *u = us[t];
        u[0] = w[0];
        u[1] = w[1];
        u[2] = w[2];
        u[3] = w[3] + c[1] * w[2] - c[2] * w[1];
        u[4] = w[4] + c[2] * w[0] - c[0] * w[2];
        u[5] = w[5] + c[0] * w[1] - c[1] * w[0];
    }
    double s = 1.0;
    int feasible = 1;
    for (Py_ssize_t i = 0; i < a[8].n0; i++) {
        double r0 = 0.0, r1 = 0.0;
        for (int k = 0; k < 6; k++) {
            double h = A2(a[8], i, k);
            r0 += h * u0[k];
            r1 += h * u1[k];
        }
        double slack = A1(a[9], i) - r0;
        if (slack < 0.0) {
            feasible = 0;
        }
        if (r1 > 1e-12 && fraction * slack < s * r1) {
            s = fraction * slack / r1;
        }
    }
    if (!feasible) {
        for (int j = 0; j < nn; j++) {
            A1(a[11], j) = b[j];
        }
        return Py_BuildValue("(dO)", 0.0, Py_False);
    }
    for (int j = 0; j < nn; j++) {
        A1(a[11], j) = s >= 1.0 ? A1(a[10], j) : b[j] + s * d[j];
    }
    return Py_BuildValue("(dO)", s < 1.0 ? s : 1.0, Py_True);
}

/* ---------------------------------------------------------------------------------------- */

#define ADJ_TOL 1e-9 /* the adjuster's feasibility and multiplier tolerance */

typedef struct {
    const char *A, *b; /* (m, n) rows and (m,) offsets, C-contiguous */
    Py_ssize_t m;
    int n;
} Rows;

#define ROW(R, i) ((const double *)((R)->A) + (i) * (R)->n)
#define OFF(R, i) (((const double *)((R)->b))[i])

/* max_i (A x - b)_i and its row */
static double worst_row(const Rows *R, const double *x, Py_ssize_t *arg)
{
    double best = -INFINITY;
    *arg = 0;
    for (Py_ssize_t i = 0; i < R->m; i++) {
        const double *a = ROW(R, i);
        double v = -OFF(R, i);
        for (int j = 0; j < R->n; j++) {
            v += a[j] * x[j];
        }
        if (v > best) {
            best = v;
            *arg = i;
        }
    }
    return best;
}

/* Projection of r onto {x : A_S x = b_S}: x = r - A_S^T lam, (A_S A_S^T) lam = A_S r - b_S.
 * Returns 0, or -1 when the Gram matrix is (nearly) singular: the NumPy code takes over. */
static int face_projection(const Rows *R, const double *r, const Py_ssize_t *S, int k, double *x,
                           double *lam)
{
    int n = R->n;
    double G[MAXN * MAXN], Ginv[MAXN * MAXN], rhs[MAXN];
    for (int p = 0; p < k; p++) {
        const double *ap = ROW(R, S[p]);
        double y = -OFF(R, S[p]);
        for (int j = 0; j < n; j++) {
            y += ap[j] * r[j];
        }
        rhs[p] = y;
        for (int q = p; q < k; q++) {
            const double *aq = ROW(R, S[q]);
            double g = 0.0;
            for (int j = 0; j < n; j++) {
                g += ap[j] * aq[j];
            }
            G[p * k + q] = g;
            G[q * k + p] = g;
        }
    }
    if (k == 1) { /* unit rows: the hyperplane projection in closed form */
        lam[0] = rhs[0];
    } else {
        if (invert(G, k, Ginv) < 0) {
            return -1;
        }
        /* unit rows: a pivot this small means nearly dependent rows, where the face's point
         * depends on rounding; the NumPy code is the reference there */
        for (int p = 0; p < k; p++) {
            if (!(fabs(G[p * k + p]) > 1e-12)) {
                return -1;
            }
        }
        for (int p = 0; p < k; p++) {
            double l = 0.0;
            for (int q = 0; q < k; q++) {
                l += Ginv[p * k + q] * rhs[q];
            }
            lam[p] = l;
        }
    }
    for (int j = 0; j < n; j++) {
        double v = r[j];
        for (int p = 0; p < k; p++) {
            v -= ROW(R, S[p])[j] * lam[p];
        }
        x[j] = v;
    }
    return 0;
}

/* Largest s in [0, 1] with A (g + s d) <= b (g inside). Reference: task_scale. */
static double ray_scale(const Rows *R, const double *g, const double *d)
{
    double best = INFINITY;
    for (Py_ssize_t i = 0; i < R->m; i++) {
        const double *a = ROW(R, i);
        double ad = 0.0, ag = 0.0;
        for (int j = 0; j < R->n; j++) {
            ad += a[j] * d[j];
            ag += a[j] * g[j];
        }
        if (ad > 1e-15) {
            double ratio = (OFF(R, i) - ag) / ad;
            best = ratio < best ? ratio : best;
        }
    }
    if (best == INFINITY) {
        return 1.0;
    }
    return best < 0.0 ? 0.0 : (best > 1.0 ? 1.0 : best);
}

PyDoc_STRVAR(euclidean_adjust_doc,
"euclidean_adjust(A, b, g, request, active, max_iterations, tau, coarse)\n"
"    -> (adjusted, exact, iterations, margin) or None\n\n"
"The Euclidean fine step of the high-speed adjuster on unit rows A tau <= b (C-contiguous),\n"
"g inside: a primal active-set method started from the stored optimum's active rows (a tuple\n"
"of row indices), exact when it stops on the KKT conditions; otherwise its last iterate is\n"
"pulled into the model along the ray from g and certified. Writes tau and coarse. None when a\n"
"face's rows are linearly dependent (the NumPy code's least squares takes over).\n"
"Reference: HighSpeedTorqueAdjuster.adjust with projection='euclidean'.");

static PyObject *euclidean_adjust(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("euclidean_adjust", 8);
    Arr a[6] = {0}; /* A, b, g, request, tau, coarse */
    Py_ssize_t max_it;
    if (bind(args[0], &a[0], "A", 2, -1, -1, 0, 'd') < 0) {
        return NULL;
    }
    Py_ssize_t m = a[0].n0, n = a[0].n1;
    if (n < 1 || n > MAXN || a[0].s1 != 8 || a[0].s0 != 8 * n) {
        PyErr_SetString(PyExc_ValueError, "A: expected C-contiguous (m, n) rows, n <= 6");
        return NULL;
    }
    if (bind(args[1], &a[1], "b", 1, m, -1, 0, 'd') < 0 ||
        bind(args[2], &a[2], "g", 1, n, -1, 0, 'd') < 0 ||
        bind(args[3], &a[3], "request", 1, n, -1, 0, 'd') < 0 ||
        get_index(args[5], &max_it, "max_iterations") < 0 ||
        bind(args[6], &a[4], "tau", 1, n, -1, 1, 'd') < 0 ||
        bind(args[7], &a[5], "coarse", 1, n, -1, 1, 'd') < 0) {
        return NULL;
    }
    if (a[1].s0 != 8) {
        PyErr_SetString(PyExc_ValueError, "b: expected a contiguous array");
        return NULL;
    }
    Rows R = {a[0].buf, a[1].buf, m, (int)n};
    double r[MAXN], g[MAXN], x[MAXN], lam[MAXN], coarse[MAXN];
    for (int j = 0; j < n; j++) {
        r[j] = A1(a[3], j);
        g[j] = A1(a[2], j);
    }
    Py_ssize_t worst;
    double v0 = worst_row(&R, r, &worst);
    if (v0 <= 0.0) {
        for (int j = 0; j < n; j++) {
            A1(a[4], j) = r[j];
            A1(a[5], j) = r[j];
        }
        return Py_BuildValue("(OOnd)", Py_False, Py_True, (Py_ssize_t)0, v0);
    }
    Py_ssize_t S[MAXN + 1];
    int k = 0;
    PyObject *seq = PySequence_Fast(args[4], "active: expected a sequence of row indices");
    if (seq == NULL) {
        return NULL;
    }
    for (Py_ssize_t p = 0; p < PySequence_Fast_GET_SIZE(seq); p++) {
        PyObject *item = PySequence_Fast_GET_ITEM(seq, p);
        Py_ssize_t i = PyNumber_AsSsize_t(item, PyExc_OverflowError);
        if (i == -1 && PyErr_Occurred()) {
            Py_DECREF(seq);
            return NULL;
        }
        if (i >= 0 && i < m) {
            if (k == n) { /* a degenerate face, more rows than dimensions: least squares */
                Py_DECREF(seq);
                Py_RETURN_NONE;
            }
            S[k++] = i;
        }
    }
    Py_DECREF(seq);
    if (k == 0) {
        S[k++] = worst;
    }
    double margin;
    Py_ssize_t j;
    if (k == 1) { /* the common case: one row's hyperplane */
        const double *ai = ROW(&R, S[0]);
        double l1 = -OFF(&R, S[0]);
        for (int q = 0; q < n; q++) {
            l1 += ai[q] * r[q];
        }
        if (l1 >= -ADJ_TOL) {
            for (int q = 0; q < n; q++) {
                x[q] = r[q] - l1 * ai[q];
            }
            margin = worst_row(&R, x, &j);
            if (margin <= ADJ_TOL) {
                for (int q = 0; q < n; q++) {
                    A1(a[4], q) = x[q];
                    A1(a[5], q) = x[q];
                }
                return Py_BuildValue("(OOnd)", Py_True, Py_True, (Py_ssize_t)0, margin);
            }
        }
    }
    if (face_projection(&R, r, S, k, x, lam) < 0) {
        Py_RETURN_NONE;
    }
    memcpy(coarse, x, sizeof(double) * n);
    int converged = 0;
    Py_ssize_t iterations = max_it;
    for (Py_ssize_t it = 1; it <= max_it; it++) {
        int low = 0;
        for (int p = 1; p < k; p++) {
            if (lam[p] < lam[low]) {
                low = p;
            }
        }
        if (k > 0 && lam[low] < -ADJ_TOL) { /* drop the row with the most negative multiplier */
            for (int p = low; p + 1 < k; p++) {
                S[p] = S[p + 1];
            }
            k--;
            if (k == 0) {
                S[k++] = worst;
            }
            if (face_projection(&R, r, S, k, x, lam) < 0) {
                Py_RETURN_NONE;
            }
            continue;
        }
        margin = worst_row(&R, x, &j);
        if (margin <= ADJ_TOL) { /* KKT: feasible with multipliers >= 0, the exact projection */
            converged = 1;
            iterations = it - 1;
            break;
        }
        int in_face = 0;
        for (int p = 0; p < k; p++) {
            in_face |= S[p] == j;
        }
        if (k >= n || in_face) {
            break;
        }
        S[k++] = j;
        if (face_projection(&R, r, S, k, x, lam) < 0) {
            Py_RETURN_NONE;
        }
    }
    int exact = converged;
    if (!converged) { /* pull the last iterate into the model along the ray from g */
        double d[MAXN];
        for (int q = 0; q < n; q++) {
            d[q] = x[q] - g[q];
        }
        double s = ray_scale(&R, g, d);
        for (int q = 0; q < n; q++) {
            x[q] = g[q] + s * d[q];
        }
        margin = worst_row(&R, x, &j);
    }
    if (margin > ADJ_TOL) { /* certify: back off along the ray from g, then g itself */
        double d[MAXN];
        for (int q = 0; q < n; q++) {
            d[q] = x[q] - g[q];
        }
        double s = ray_scale(&R, g, d);
        for (int q = 0; q < n; q++) {
            x[q] = g[q] + s * d[q];
        }
        margin = worst_row(&R, x, &j);
        exact = 0;
        if (margin > ADJ_TOL) {
            memcpy(x, g, sizeof(double) * n);
            margin = worst_row(&R, x, &j);
        }
    }
    for (int q = 0; q < n; q++) {
        A1(a[4], q) = x[q];
        A1(a[5], q) = coarse[q];
    }
    return Py_BuildValue("(OOnd)", Py_True, exact ? Py_True : Py_False, iterations, margin);
}

/* ---------------------------------------------------------------------------------------- */

PyDoc_STRVAR(segment_point_doc,
"segment_point(normal, offset, start, end, out) -> bool\n\n"
"Writes start + s (end - start), s = (offset - normal.start) / normal.(end - start) clamped to\n"
"[0, 1], into out; False (out untouched) when normal.(end - start) <= 1e-15.\n"
"Reference: HalfSpace.segment_point.");

static PyObject *segment_point(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("segment_point", 5);
    Arr a[4] = {0}; /* normal, start, end, out */
    double offset;
    if (bind(args[0], &a[0], "normal", 1, -1, -1, 0, 'd') < 0 ||
        get_double(args[1], &offset, "offset") < 0 ||
        bind(args[2], &a[1], "start", 1, a[0].n0, -1, 0, 'd') < 0 ||
        bind(args[3], &a[2], "end", 1, a[0].n0, -1, 0, 'd') < 0 ||
        bind(args[4], &a[3], "out", 1, a[0].n0, -1, 1, 'd') < 0) {
        return NULL;
    }
    Py_ssize_t n = a[0].n0;
    double nd = 0.0, ns = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) {
        double ni = A1(a[0], i), si = A1(a[1], i);
        nd += ni * (A1(a[2], i) - si);
        ns += ni * si;
    }
    int ok = nd > 1e-15;
    if (ok) {
        double s = (offset - ns) / nd;
        s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
        for (Py_ssize_t i = 0; i < n; i++) {
            double si = A1(a[1], i);
            A1(a[3], i) = si + s * (A1(a[2], i) - si);
        }
    }
    return PyBool_FromLong(ok);
}

/* ---------------------------------------------------------------------------------------- */

static PyMethodDef methods[] = {
    {"tick_input_ok", (PyCFunction)(void (*)(void))tick_input_ok, METH_FASTCALL,
     tick_input_ok_doc},
    {"momentum_reset", (PyCFunction)(void (*)(void))momentum_reset, METH_FASTCALL,
     momentum_reset_doc},
    {"momentum_step", (PyCFunction)(void (*)(void))momentum_step, METH_FASTCALL,
     momentum_step_doc},
    {"latch_update", (PyCFunction)(void (*)(void))latch_update, METH_FASTCALL, latch_update_doc},
    {"task_limit", (PyCFunction)(void (*)(void))task_limit, METH_FASTCALL, task_limit_doc},
    {"torque_rows", (PyCFunction)(void (*)(void))torque_rows, METH_FASTCALL, torque_rows_doc},
    {"segment_point", (PyCFunction)(void (*)(void))segment_point, METH_FASTCALL,
     segment_point_doc},
    {"free_motion_limit", (PyCFunction)(void (*)(void))free_motion_limit, METH_FASTCALL,
     free_motion_limit_doc},
    {"euclidean_adjust", (PyCFunction)(void (*)(void))euclidean_adjust, METH_FASTCALL,
     euclidean_adjust_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "steadyarm._kernels",
    .m_doc = "Compiled kernels of the 1 kHz arm limiter; see steadyarm.kernels.",
    .m_size = -1,
    .m_methods = methods,
};

PyMODINIT_FUNC PyInit__kernels(void)
{
    import_array();
    return PyModule_Create(&module);
}
