/*
 * steadyarm._kernels: the CPython/NumPy binding of the 1 kHz arm limiter's compiled kernels
 * ([0045]-[0058]; the maths is in csrc/, plain C on strided double arrays).
 *
 * Each kernel is the exact arithmetic of a NumPy reference in the package (named in its
 * docstring); tests run both on the same inputs and compare. They exist because the 1 kHz tick
 * is made of many tiny array operations, each of which costs NumPy a microsecond or more of call
 * overhead: here one call does the whole step. Arrays are read in place (float64, any strides),
 * so NumPy views and Pinocchio's arrays go in without copies.
 *
 * This file only checks the arguments, builds the views csrc/view.h describes and builds the
 * results. No kernel allocates on the heap or keeps state: buffers passed as "out" are written
 * in place.
 */
#define PY_SSIZE_T_CLEAN
#define NPY_NO_DEPRECATED_API NPY_2_0_API_VERSION
#include <Python.h>
#include <numpy/arrayobject.h>
#include <math.h>
#include <limits.h>
#include <string.h>

#include "csrc/coplanar.h"
#include "csrc/euclidean.h"
#include "csrc/free_motion.h"
#include "csrc/hull_refit.h"
#include "csrc/observer.h"
#include "csrc/ray.h"
#include "csrc/rigid_body.h"
#include "csrc/torque_rows.h"
#include "csrc/view.h"

#define MAXN SA_MAXN /* the square-Jacobian kernels handle up to 6 arm joints */
#define MAXROWS 4096 /* rows of a stance's base set the kernels take; more: the NumPy code */

typedef struct {
    char *buf;
    Py_ssize_t n0, n1, s0, s1; /* strides in bytes, as NumPy's */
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

/* Views of a bound array, strides in elements. Aligned arrays have strides that are multiples
 * of 8 along every axis longer than 1; along the others only index 0 is ever read. */
static sa_cvec cvec(const Arr *a)
{
    return (sa_cvec){(const double *)a->buf, a->n0, a->s0 / (Py_ssize_t)sizeof(double)};
}

static sa_vec vec(const Arr *a)
{
    return (sa_vec){(double *)a->buf, a->n0, a->s0 / (Py_ssize_t)sizeof(double)};
}

static sa_cmat cmat(const Arr *a)
{
    const Py_ssize_t w = sizeof(double);
    return (sa_cmat){(const double *)a->buf, a->n0, a->n1, a->s0 / w, a->s1 / w};
}

static sa_mat mat(const Arr *a)
{
    const Py_ssize_t w = sizeof(double);
    return (sa_mat){(double *)a->buf, a->n0, a->n1, a->s0 / w, a->s1 / w};
}

static sa_bvec bvec(const Arr *a)
{
    return (sa_bvec){(unsigned char *)a->buf, a->n0, a->s0};
}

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

PyDoc_STRVAR(tick_input_check_doc,
"tick_input_check(bounds, q, dq, request, measured, contacts) -> int\n\n"
"1 (invalid) unless every |x| <= bound over the concatenation (q, dq, request, measured)\n"
"(NaN fails) and the base quaternion q[3:7] has |q|^2 within 1e-3 of 1; else 2 (implausible)\n"
"when R(q) puts a contact (rows of contacts (k, 3): offsets from the centre of gravity in the\n"
"base frame [m]) at or above the centre of gravity; else 0. Reference: ArmLimiter's NumPy\n"
"input check.");

static PyObject *tick_input_check(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("tick_input_check", 6);
    Arr a[6];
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
    if (bind(args[5], &a[5], "contacts", 2, -1, 3, 0, 'd') < 0) {
        return NULL;
    }
    const sa_cvec parts[4] = {cvec(&a[1]), cvec(&a[2]), cvec(&a[3]), cvec(&a[4])};
    return PyLong_FromLong(sa_tick_input_check(cvec(&a[0]), parts, 4, cmat(&a[5])));
}

/* ---------------------------------------------------------------------------------------- */

/* args: M, n, dq, lo, then the state M_prev (n_arm, nv), n_prev (n_arm,), dq_prev (nv,) at
 * state_at..state_at+2. Binds a[0..2] and a[3..5] and fills *s; returns n_arm, or -1. */
static Py_ssize_t bind_momentum(PyObject *const *args, Arr *a, int state_at, sa_momentum *s)
{
    Py_ssize_t lo;
    if (bind(args[2], &a[2], "dq", 1, -1, -1, 0, 'd') < 0 ||
        bind(args[state_at + 1], &a[4], "n_prev", 1, -1, -1, 1, 'd') < 0) {
        return -1;
    }
    Py_ssize_t nv = a[2].n0, n = a[4].n0;
    if (bind(args[0], &a[0], "M", 2, nv, nv, 0, 'd') < 0 ||
        bind(args[1], &a[1], "n", 1, nv, -1, 0, 'd') < 0 || get_index(args[3], &lo, "lo") < 0 ||
        bind(args[state_at], &a[3], "M_prev", 2, n, nv, 1, 'd') < 0 ||
        bind(args[state_at + 2], &a[5], "dq_prev", 1, nv, -1, 1, 'd') < 0) {
        return -1;
    }
    if (lo < 0 || lo + n > nv) {
        PyErr_SetString(PyExc_ValueError, "lo: the arm rows lo..lo+n must lie inside nv");
        return -1;
    }
    *s = (sa_momentum){.M = cmat(&a[0]), .n = cvec(&a[1]), .dq = cvec(&a[2]), .lo = lo,
                       .n_arm = n, .M_prev = mat(&a[3]), .n_prev = vec(&a[4]),
                       .dq_prev = vec(&a[5])};
    return n;
}

PyDoc_STRVAR(momentum_reset_doc,
"momentum_reset(M, n, dq, lo, M_prev, n_prev, dq_prev) -> None\n\n"
"Stores the arm rows lo..lo+n_arm of M [kg m^2] and of n = C dq + g [N m], and dq, as the\n"
"previous sample. Reference: MomentumObserver._reset.");

static PyObject *momentum_reset(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("momentum_reset", 7);
    Arr a[6] = {0};
    sa_momentum s;
    if (bind_momentum(args, a, 4, &s) < 0) {
        return NULL;
    }
    sa_momentum_store(&s);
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
    (void)self;
    CHECK_NARGS("momentum_step", 11);
    Arr a[9] = {0}; /* M, n, dq, M_prev, n_prev, dq_prev, tau, gain, r */
    sa_momentum s;
    double dt;
    Py_ssize_t n = bind_momentum(args, a, 7, &s);
    if (n < 0 || bind(args[4], &a[6], "tau", 1, n, -1, 0, 'd') < 0 ||
        get_double(args[5], &dt, "dt") < 0 || bind(args[6], &a[7], "gain", 1, n, -1, 0, 'd') < 0 ||
        bind(args[10], &a[8], "r", 1, n, -1, 1, 'd') < 0) {
        return NULL;
    }
    sa_momentum_step(&s, cvec(&a[6]), dt, cvec(&a[7]), vec(&a[8]));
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
    (void)self;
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
    const sa_cvec collision = cvec(&a[3]);
    return PyLong_FromLong(sa_latch_update(cvec(&a[0]), cvec(&a[1]), cvec(&a[2]),
                                           has_collision ? &collision : NULL, bvec(&a[4])));
}

/* ---------------------------------------------------------------------------------------- */

PyDoc_STRVAR(joint_stop_filter_doc,
"joint_stop_filter(q_arm, near_lower, near_upper, residual, out) -> int\n\n"
"The residual without the joint stops' reaction: out = residual with 0 where q_arm < near_lower\n"
"and residual > 0 or q_arm > near_upper and residual < 0. Returns how many entries were zeroed;\n"
"out is written only when that is not 0. Reference: ArmLimiter._without_joint_stops.");

static PyObject *joint_stop_filter(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("joint_stop_filter", 5);
    Arr a[5] = {0};
    if (bind(args[0], &a[0], "q_arm", 1, -1, -1, 0, 'd') < 0) {
        return NULL;
    }
    Py_ssize_t n = a[0].n0;
    if (bind(args[1], &a[1], "near_lower", 1, n, -1, 0, 'd') < 0 ||
        bind(args[2], &a[2], "near_upper", 1, n, -1, 0, 'd') < 0 ||
        bind(args[3], &a[3], "residual", 1, n, -1, 0, 'd') < 0 ||
        bind(args[4], &a[4], "out", 1, n, -1, 1, 'd') < 0) {
        return NULL;
    }
    return PyLong_FromLong(
        sa_joint_stop_filter(cvec(&a[0]), cvec(&a[1]), cvec(&a[2]), cvec(&a[3]), vec(&a[4])));
}

/* ---------------------------------------------------------------------------------------- */

PyDoc_STRVAR(rate_filter_doc,
"rate_filter(acc, dq, dq_prev, keep, gain) -> None\n\n"
"The filtered rate of change, in place: acc = acc keep + (dq - dq_prev) gain, then dq_prev = dq.\n"
"Reference: FreeMotionLimiter.observe.");

static PyObject *rate_filter(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("rate_filter", 5);
    Arr a[4] = {0}; /* acc, dq, dq_prev, gain */
    double keep;
    if (bind(args[0], &a[0], "acc", 1, -1, -1, 1, 'd') < 0) {
        return NULL;
    }
    Py_ssize_t n = a[0].n0;
    if (bind(args[1], &a[1], "dq", 1, n, -1, 0, 'd') < 0 ||
        bind(args[2], &a[2], "dq_prev", 1, n, -1, 1, 'd') < 0 ||
        get_double(args[3], &keep, "keep") < 0 ||
        bind(args[4], &a[3], "gain", 1, n, -1, 0, 'd') < 0) {
        return NULL;
    }
    sa_rate_filter(vec(&a[0]), cvec(&a[1]), vec(&a[2]), keep, cvec(&a[3]));
    Py_RETURN_NONE;
}

/* ---------------------------------------------------------------------------------------- */

/* The stance and pose arguments of task_limit and torque_rows. */
typedef struct {
    Arr H, h, sign, J, ee, com, ref, mg, g;
    Py_ssize_t m;
} PoseArgs;

/* args: H (transposed: H^T, C-contiguous), h, sign, J, ee_point, com, reference, mg, g.
 * Returns 0, or -1 with the error set. */
static int pose_bind(PyObject *const *args, PoseArgs *P, int transposed)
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
    if (P->g.n0 != 6) {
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
    return 0;
}

static sa_pose pose_view(const PoseArgs *P)
{
    return (sa_pose){.J = cmat(&P->J), .ee = cvec(&P->ee), .com = cvec(&P->com),
                     .ref = cvec(&P->ref), .mg = cvec(&P->mg), .g = cvec(&P->g)};
}

static sa_base_rows rows_view(const PoseArgs *P, double fraction)
{
    return (sa_base_rows){
        .H = cmat(&P->H), .h = cvec(&P->h), .sign = cvec(&P->sign), .fraction = fraction};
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
    (void)self;
    CHECK_NARGS("task_limit", 13);
    PoseArgs P;
    memset(&P, 0, sizeof P);
    Arr x[3] = {0}; /* request, limits, tau */
    double fraction;
    if (pose_bind(args, &P, 1) < 0 || bind(args[9], &x[0], "request", 1, 6, -1, 0, 'd') < 0 ||
        bind(args[10], &x[1], "limits", 1, 6, -1, 0, 'd') < 0 ||
        get_double(args[11], &fraction, "fraction") < 0 ||
        bind(args[12], &x[2], "tau", 1, 6, -1, 1, 'd') < 0) {
        return NULL;
    }
    /* the rows' pass, 3 m doubles: static, not on the stack (96 kB); the GIL serialises calls */
    static double scratch[3 * MAXROWS];
    const sa_pose pose = pose_view(&P);
    const sa_base_rows rows = rows_view(&P, fraction);
    sa_task_result res;
    if (!sa_task_limit(&pose, &rows, cvec(&x[0]), cvec(&x[1]), vec(&x[2]), scratch, &res)) {
        Py_RETURN_NONE;
    }
    return Py_BuildValue("(ddO)", res.s, res.margin, res.g_inside ? Py_True : Py_False);
}

PyDoc_STRVAR(torque_rows_doc,
"torque_rows(H, h, sign, J, ee_point, com, reference, mg, g, fraction, A, b, N) -> float | None\n\n"
"Writes the base rows of the model at this pose into the first m rows of A (unit rows) and b,\n"
"scaled by fraction about g, and the wrench map N = (J^T)^-1 into N; returns max(A g - b) over\n"
"all rows of A (> 0: g(q) is outside). None (nothing written) when J^T is singular or\n"
"ill-conditioned. Reference: TorqueRows.update.");

static PyObject *torque_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("torque_rows", 13);
    PoseArgs P;
    memset(&P, 0, sizeof P);
    Arr x[3] = {0}; /* A, b, N */
    double fraction;
    if (pose_bind(args, &P, 0) < 0 || get_double(args[9], &fraction, "fraction") < 0 ||
        bind(args[10], &x[0], "A", 2, -1, 6, 1, 'd') < 0 ||
        bind(args[11], &x[1], "b", 1, x[0].n0, -1, 1, 'd') < 0 ||
        bind(args[12], &x[2], "N", 2, 6, 6, 1, 'd') < 0) {
        return NULL;
    }
    if (x[0].n0 < P.m) {
        PyErr_SetString(PyExc_ValueError, "A: fewer rows than H");
        return NULL;
    }
    const sa_pose pose = pose_view(&P);
    const sa_base_rows rows = rows_view(&P, fraction);
    double g_margin;
    if (!sa_torque_rows(&pose, &rows, mat(&x[0]), vec(&x[1]), mat(&x[2]), &g_margin)) {
        Py_RETURN_NONE;
    }
    return PyFloat_FromDouble(g_margin);
}

/* ---------------------------------------------------------------------------------------- */

PyDoc_STRVAR(free_motion_limit_doc,
"free_motion_limit(M_aa, b_a, Ag, dAg, dq, lo, com, reference, bias, Hc, hc, request, fraction,\n"
"                  tau) -> (scale, feasible) or None\n\n"
"The free-motion limit [0054] for the arm joints, Ag's columns lo..lo+n_arm: with base and legs\n"
"held still the arm accelerates by M_aa^-1 (request - b_a), M_aa the arm block of M and b_a the\n"
"arm rows of n = C dq + g, and the contact wrench\n"
"about the centre of gravity is dAg dq - bias plus Ag_a M_aa^-1 (request - b_a), bias (6,) =\n"
"[mg; 0] less the measured motion of base and legs. Moved to the reference point, it must\n"
"satisfy the contact rows Hc w <= hc; the request is scaled about b_a until it does, using\n"
"`fraction` of the slack. Writes tau; feasible is False when even b_a leaves the set (then the\n"
"scale in [0, 1], on a grid of 21, that leaves it least). None when M_aa is singular. M_aa is\n"
"read from its upper triangle.\n"
"Reference: FreeMotionLimiter.limit.");

static PyObject *free_motion_limit(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("free_motion_limit", 14);
    Arr a[13] = {0};
    Py_ssize_t lo;
    double fraction;
    /* M_aa, b_a, Ag, dAg, dq, com, reference, bias, Hc, hc, request, tau */
    if (bind(args[4], &a[4], "dq", 1, -1, -1, 0, 'd') < 0 ||
        bind(args[11], &a[10], "request", 1, -1, -1, 0, 'd') < 0) {
        return NULL;
    }
    Py_ssize_t nv = a[4].n0, n = a[10].n0;
    if (n < 1 || n > MAXN) {
        PyErr_SetString(PyExc_ValueError, "request: 1 to 6 arm joints");
        return NULL;
    }
    if (bind(args[0], &a[0], "M_aa", 2, n, n, 0, 'd') < 0 ||
        bind(args[1], &a[1], "b_a", 1, n, -1, 0, 'd') < 0 ||
        bind(args[2], &a[2], "Ag", 2, 6, nv, 0, 'd') < 0 ||
        bind(args[3], &a[3], "dAg", 2, 6, nv, 0, 'd') < 0 || get_index(args[5], &lo, "lo") < 0 ||
        bind(args[6], &a[5], "com", 1, 3, -1, 0, 'd') < 0 ||
        bind(args[7], &a[6], "reference", 1, 3, -1, 0, 'd') < 0 ||
        bind(args[8], &a[7], "bias", 1, 6, -1, 0, 'd') < 0 ||
        bind(args[9], &a[8], "Hc", 2, -1, 6, 0, 'd') < 0 ||
        bind(args[10], &a[9], "hc", 1, a[8].n0, -1, 0, 'd') < 0 ||
        get_double(args[12], &fraction, "fraction") < 0 ||
        bind(args[13], &a[11], "tau", 1, n, -1, 1, 'd') < 0) {
        return NULL;
    }
    if (lo < 0 || lo + n > nv) {
        PyErr_SetString(PyExc_ValueError, "lo: the arm columns lo..lo+n must lie inside nv");
        return NULL;
    }
    const sa_free_motion in = {.M_aa = cmat(&a[0]), .b_a = cvec(&a[1]), .Ag = cmat(&a[2]),
                               .dAg = cmat(&a[3]), .dq = cvec(&a[4]), .lo = lo,
                               .com = cvec(&a[5]), .ref = cvec(&a[6]), .bias = cvec(&a[7]),
                               .Hc = cmat(&a[8]), .hc = cvec(&a[9]), .request = cvec(&a[10])};
    sa_free_motion_result res;
    if (sa_free_motion_limit(&in, fraction, vec(&a[11]), &res) < 0) {
        Py_RETURN_NONE;
    }
    return Py_BuildValue("(dO)", res.scale, res.feasible ? Py_True : Py_False);
}

/* ---------------------------------------------------------------------------------------- */

/* The stored active rows: the first SA_ADJ_MAX_START in-range indices of `obj` (others
 * skipped) into S, the warm start of the fine step. Returns their count, or -1 with the error
 * set. */
static int parse_active(PyObject *obj, Py_ssize_t m, ptrdiff_t *S)
{
    PyObject *seq = PySequence_Fast(obj, "active: expected a sequence of row indices");
    if (seq == NULL) {
        return -1;
    }
    int k = 0;
    for (Py_ssize_t p = 0; p < PySequence_Fast_GET_SIZE(seq) && k < SA_ADJ_MAX_START; p++) {
        Py_ssize_t i = PyNumber_AsSsize_t(PySequence_Fast_GET_ITEM(seq, p), PyExc_OverflowError);
        if (i == -1 && PyErr_Occurred()) {
            k = -1;
            break;
        }
        if (i >= 0 && i < m) {
            S[k++] = i;
        }
    }
    Py_DECREF(seq);
    return k;
}

static void store(const Arr *out, const double *x, int n)
{
    for (int q = 0; q < n; q++) {
        *(double *)(out->buf + q * out->s0) = x[q];
    }
}

PyDoc_STRVAR(euclidean_adjust_doc,
"euclidean_adjust(A, b, g, request, active, max_iterations, tau, coarse)\n"
"    -> (adjusted, exact, iterations, margin)\n\n"
"The Euclidean fine step of the high-speed adjuster on unit rows A tau <= b (C-contiguous),\n"
"g inside: Goldfarb and Idnani's dual active-set method started from the stored optimum's\n"
"active rows (a sequence of row indices; dependent ones and those past the first 24 are\n"
"skipped), exact when it stops on the KKT conditions; otherwise (max_iterations rows added)\n"
"the nearer to the request of its last iterate and the coarse point, each pulled into the\n"
"model along the ray from g, certified. Writes tau and coarse.\n"
"Reference: EuclideanAdjuster.project (the NumPy backend's fine step, daqp warm-started).");

static PyObject *euclidean_adjust(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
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
    const sa_rows R = {(const double *)a[0].buf, (const double *)a[1].buf, m, (int)n};
    double r[MAXN], g[MAXN], x[MAXN], coarse[MAXN];
    const sa_cvec rv = cvec(&a[3]), gv = cvec(&a[2]);
    for (int j = 0; j < n; j++) {
        r[j] = SA_AT(rv, j);
        g[j] = SA_AT(gv, j);
    }
    ptrdiff_t worst;
    const double v0 = sa_worst_row(&R, r, &worst);
    if (v0 <= 0.0) { /* inside already: the request stands (the active rows are not read) */
        store(&a[4], r, (int)n);
        store(&a[5], r, (int)n);
        return Py_BuildValue("(OOnd)", Py_False, Py_True, (Py_ssize_t)0, v0);
    }
    ptrdiff_t S[SA_ADJ_MAX_START];
    const int k = parse_active(args[4], m, S);
    if (k < 0) {
        return NULL;
    }
    sa_euclidean_result res;
    sa_euclidean_adjust(&R, g, r, S, k, worst, max_it, x, coarse, &res);
    store(&a[4], x, (int)n);
    store(&a[5], coarse, (int)n);
    return Py_BuildValue("(OOnd)", Py_True, res.exact ? Py_True : Py_False,
                         (Py_ssize_t)res.iterations, res.margin);
}

/* The attribute names the Euclidean tick reads, interned once at import (PyInit__kernels):
 * PyObject_GetAttrString would build the name anew on every call. */
static PyObject *name_request, *name_active;

/* The stored optimum nearest to r among `optima` (a sequence of objects with a float64
 * `request` (n,) and an `active` sequence): the first smallest |x|^2 - 2 r.x, as
 * TorqueStorage.nearest_optimum picks it; the only one without a distance. Returns a new
 * reference, None when there are none, or NULL with the error set. */
static PyObject *nearest_optimum(PyObject *optima, const double *r, int n)
{
    PyObject *seq = PySequence_Fast(optima, "optima: expected a sequence");
    if (seq == NULL) {
        return NULL;
    }
    const Py_ssize_t count = PySequence_Fast_GET_SIZE(seq);
    PyObject *best = count == 1 ? PySequence_Fast_GET_ITEM(seq, 0) : Py_None;
    double best_d = INFINITY;
    for (Py_ssize_t p = 0; count > 1 && p < count; p++) {
        PyObject *opt = PySequence_Fast_GET_ITEM(seq, p);
        PyObject *req = PyObject_GetAttr(opt, name_request);
        Arr x;
        if (req == NULL || bind(req, &x, "optima[].request", 1, n, -1, 0, 'd') < 0) {
            Py_XDECREF(req);
            Py_DECREF(seq);
            return NULL;
        }
        const sa_cvec xv = cvec(&x);
        double sq = 0.0, rx = 0.0;
        for (int j = 0; j < n; j++) {
            sq += SA_AT(xv, j) * SA_AT(xv, j);
            rx += SA_AT(xv, j) * r[j];
        }
        Py_DECREF(req);
        const double dist = sq - 2.0 * rx;
        if (dist < best_d || best == Py_None) {
            best_d = dist;
            best = opt;
        }
    }
    Py_INCREF(best);
    Py_DECREF(seq);
    return best;
}

PyDoc_STRVAR(euclidean_limit_doc,
"euclidean_limit(Ht, h, sign, J, ee_point, com, reference, mg, g, fraction, request, optima,\n"
"                max_iterations, A, b, N, tau, coarse)\n"
"    -> (g_margin, adjusted, exact, iterations, margin, scale) or None\n\n"
"The Euclidean tick on six joints in one call: the model's rows at this pose (as torque_rows,\n"
"from Ht = H^T, C-contiguous (6, m); the base rows into the first m rows of A and b, both\n"
"C-contiguous, the rows past m the actuator rows as given; N the wrench map); then, when g is\n"
"inside (g_margin = max(A g - b) <= 0) and the request is not, the stored optimum nearest to\n"
"the request among optima (objects with request and active, one stance's, as\n"
"TorqueStorage.nearest_optimum picks it) and euclidean_adjust on those rows from its active\n"
"rows. tau and coarse get the request itself when it is inside; margin is max(A tau - b);\n"
"scale the share of tau - g kept along request - g, in [0, 1] (1 when nothing is adjusted).\n"
"None (nothing written) when J^T is singular or ill-conditioned.\n"
"Reference: TorqueStorage.nearest_optimum, TorqueRows.update, then EuclideanAdjuster.project.");

static PyObject *euclidean_limit(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("euclidean_limit", 18);
    PoseArgs P;
    memset(&P, 0, sizeof P);
    Arr x[6] = {0}; /* request, A, b, N, tau, coarse */
    double fraction;
    Py_ssize_t max_it;
    if (pose_bind(args, &P, 1) < 0 || get_double(args[9], &fraction, "fraction") < 0 ||
        bind(args[10], &x[0], "request", 1, 6, -1, 0, 'd') < 0 ||
        get_index(args[12], &max_it, "max_iterations") < 0 ||
        bind(args[13], &x[1], "A", 2, -1, 6, 1, 'd') < 0 ||
        bind(args[14], &x[2], "b", 1, x[1].n0, -1, 1, 'd') < 0 ||
        bind(args[15], &x[3], "N", 2, 6, 6, 1, 'd') < 0 ||
        bind(args[16], &x[4], "tau", 1, 6, -1, 1, 'd') < 0 ||
        bind(args[17], &x[5], "coarse", 1, 6, -1, 1, 'd') < 0) {
        return NULL;
    }
    const Py_ssize_t mt = x[1].n0;
    if (mt < P.m || x[1].s1 != 8 || x[1].s0 != 48 || x[2].s0 != 8) {
        PyErr_SetString(PyExc_ValueError,
                        "A, b: expected C-contiguous (mt, 6) and (mt,) arrays, mt >= m");
        return NULL;
    }
    /* the rows' pass, 9 m doubles: static, not on the stack; the GIL serialises calls */
    static double scratch[9 * MAXROWS];
    double r[MAXN], g[MAXN], tau[MAXN], coarse[MAXN];
    const sa_cvec rv = cvec(&x[0]), gv = cvec(&P.g);
    for (int j = 0; j < 6; j++) {
        r[j] = SA_AT(rv, j);
        g[j] = SA_AT(gv, j);
    }
    const sa_pose pose = pose_view(&P);
    const sa_base_rows rows = rows_view(&P, fraction);
    double *A = (double *)x[1].buf, *b = (double *)x[2].buf;
    sa_euclidean_rows_result at;
    if (!sa_euclidean_rows(&pose, &rows, r, mt, A, b, mat(&x[3]), scratch, &at)) {
        Py_RETURN_NONE;
    }
    if (at.g_margin > 0.0 || at.r_margin <= 0.0) { /* nothing to adjust: the request stands */
        store(&x[4], r, 6);
        store(&x[5], r, 6);
        return Py_BuildValue("(dOOndd)", at.g_margin, Py_False, Py_True, (Py_ssize_t)0,
                             at.r_margin, 1.0);
    }
    PyObject *stored = nearest_optimum(args[11], r, 6);
    if (stored == NULL) {
        return NULL;
    }
    ptrdiff_t S[SA_ADJ_MAX_START];
    int k = 0;
    if (stored != Py_None) {
        PyObject *active = PyObject_GetAttr(stored, name_active);
        k = active == NULL ? -1 : parse_active(active, mt, S);
        Py_XDECREF(active);
    }
    Py_DECREF(stored);
    if (k < 0) {
        return NULL;
    }
    /* the base rows' columns, still in scratch, make the step's passes over the rows vectorise;
     * (A g - b)'s m doubles are free for its work */
    const sa_rows R = {A, b, mt, 6, scratch, scratch + 6 * P.m, P.m};
    sa_euclidean_result res;
    sa_euclidean_adjust(&R, g, r, S, k, at.worst, max_it, tau, coarse, &res);
    store(&x[4], tau, 6);
    store(&x[5], coarse, 6);
    return Py_BuildValue("(dOOndd)", at.g_margin, Py_True, res.exact ? Py_True : Py_False,
                         (Py_ssize_t)res.iterations, res.margin,
                         sa_interaction_scale(g, r, tau, 6));
}

/* ---------------------------------------------------------------------------------------- */

PyDoc_STRVAR(segment_point_doc,
"segment_point(normal, offset, start, end, out) -> bool\n\n"
"Writes start + s (end - start), s = (offset - normal.start) / normal.(end - start) clamped to\n"
"[0, 1], into out; False (out untouched) when normal.(end - start) <= 1e-15.\n"
"Reference: HalfSpace.segment_point.");

static PyObject *segment_point(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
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
    return PyBool_FromLong(
        sa_segment_point(cvec(&a[0]), offset, cvec(&a[1]), cvec(&a[2]), vec(&a[3])));
}

/* ---------------------------------------------------------------------------------------- */

PyDoc_STRVAR(coplanar_facets_doc,
"coplanar_facets(R, points, friction, G, sides) -> ndarray | None\n\n"
"Unit facet normals (m, 6), world axes, of the contact wrench set of 1 to 4 point feet on one\n"
"plane: R (3, 3) world -> plane frame (rows t1, t2, n), points (n, 3) [m], friction (n,) [-],\n"
"G (n sides, 6) the feet's generators, foot-major; 3 <= sides <= 64. None when an eigenvalue\n"
"iteration did not converge. Base rate, not the 1 kHz path: allocates its scratch and releases\n"
"the GIL. Reference: steadyarm.stabilizer.coplanar_points.facets' NumPy code.");

static PyObject *coplanar_facets(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("coplanar_facets", 5);
    Arr a[4] = {0}; /* R, points, friction, G */
    Py_ssize_t sides;
    if (bind(args[0], &a[0], "R", 2, 3, 3, 0, 'd') < 0 ||
        bind(args[1], &a[1], "points", 2, -1, 3, 0, 'd') < 0 ||
        bind(args[2], &a[2], "friction", 1, a[1].n0, -1, 0, 'd') < 0 ||
        get_index(args[4], &sides, "sides") < 0) {
        return NULL;
    }
    const Py_ssize_t n = a[1].n0;
    if (n < 1 || n > SA_COPLANAR_MAX_FEET) {
        PyErr_Format(PyExc_ValueError, "points: 1 to %d feet, got %zd", SA_COPLANAR_MAX_FEET, n);
        return NULL;
    }
    if (sides < 3 || sides > SA_COPLANAR_MAX_SIDES) {
        PyErr_Format(PyExc_ValueError, "sides: 3 to %d pyramid edges, got %zd",
                     SA_COPLANAR_MAX_SIDES, sides);
        return NULL;
    }
    if (bind(args[3], &a[3], "G", 2, n * sides, 6, 0, 'd') < 0) {
        return NULL;
    }
    const ptrdiff_t rows = sa_coplanar_max_rows((int)n, (int)sides);
    const size_t doubles = sa_coplanar_work((int)n, (int)sides) + (size_t)rows * 6;
    double *work = PyMem_RawMalloc(doubles * sizeof(double));
    if (work == NULL) {
        return PyErr_NoMemory();
    }
    double *facets = work + (doubles - (size_t)rows * 6);
    ptrdiff_t m;
    Py_BEGIN_ALLOW_THREADS
    m = sa_coplanar_facets((int)n, (int)sides, cmat(&a[0]), cmat(&a[1]), cvec(&a[2]),
                           cmat(&a[3]), work, facets);
    Py_END_ALLOW_THREADS
    if (m < 0) {
        PyMem_RawFree(work);
        Py_RETURN_NONE;
    }
    npy_intp shape[2] = {m, 6};
    PyObject *out = PyArray_SimpleNew(2, shape, NPY_DOUBLE);
    if (out != NULL) {
        memcpy(PyArray_DATA((PyArrayObject *)out), facets, (size_t)m * 6 * sizeof(double));
    }
    PyMem_RawFree(work);
    return out;
}

/* ---------------------------------------------------------------------------------------- */

#define RB_CAPSULE "steadyarm._kernels.rigid_body_model"

static void rb_free(sa_rb_model *m)
{
    if (m != NULL) {
        PyMem_Free(m->arm_joint);
        PyMem_Free(m->joint);
        PyMem_Free(m->armature);
        PyMem_Free(m->work);
        PyMem_Free(m);
    }
}

static void rb_capsule_free(PyObject *capsule)
{
    rb_free(PyCapsule_GetPointer(capsule, RB_CAPSULE));
}

/* The ints of a sequence into out[0..*len), *len its length (at most cap). */
static int get_ints(PyObject *obj, const char *name, int *out, Py_ssize_t cap, Py_ssize_t *len)
{
    PyObject *seq = PySequence_Fast(obj, "expected a sequence of ints");
    if (seq == NULL) {
        return -1;
    }
    const Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
    if (n > cap) {
        Py_DECREF(seq);
        PyErr_Format(PyExc_ValueError, "%s: expected at most %zd entries, got %zd", name, cap, n);
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        Py_ssize_t x;
        if (get_index(PySequence_Fast_GET_ITEM(seq, i), &x, name) < 0 || x < INT_MIN ||
            x > INT_MAX) {
            Py_DECREF(seq);
            if (!PyErr_Occurred()) {
                PyErr_Format(PyExc_ValueError, "%s: an entry out of range", name);
            }
            return -1;
        }
        out[i] = (int)x;
    }
    Py_DECREF(seq);
    *len = n;
    return 0;
}

PyDoc_STRVAR(rigid_body_model_doc,
"rigid_body_model(joints, values, gravity, armature, arm, ee_joint, ee_placement) -> capsule\n\n"
"The description of a Pinocchio model the rigid_body_* kernels read, built once. joints: 4 ints\n"
"per joint 1..nj-1 (parent, kind: 0 free-flyer, 1 RX, 2 RY, 3 RZ, 4 revolute about values'\n"
"axis, idx_q, idx_v); joint 1 the free-flyer root, the others revolute. values (nj-1, 25): the\n"
"joint's placement in its parent's frame (R row-major, p [m]), axis (3), body mass [kg], centre\n"
"of mass in the joint frame (3) [m], inertia about it (xx, xy, xz, yy, yz, zz) [kg m^2].\n"
"gravity (3,) world [m/s^2]; armature (nv,) [kg m^2]; arm: the arm joints' ids (revolute), in\n"
"the order of the outputs' arm columns; ee_joint: the end-effector frame's joint (0: none),\n"
"ee_placement (12,) the frame in it (R row-major, p [m]). Reference: TickDynamics.build.");

static PyObject *rigid_body_model(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("rigid_body_model", 7);
    Arr a[4] = {0}; /* values, gravity, armature, ee_placement */
    Py_ssize_t ee_joint, len;
    if (bind(args[1], &a[0], "values", 2, -1, SA_RB_VALUES, 0, 'd') < 0 ||
        bind(args[2], &a[1], "gravity", 1, 3, -1, 0, 'd') < 0 ||
        bind(args[3], &a[2], "armature", 1, -1, -1, 0, 'd') < 0 ||
        get_index(args[5], &ee_joint, "ee_joint") < 0 ||
        bind(args[6], &a[3], "ee_placement", 1, 12, -1, 0, 'd') < 0) {
        return NULL;
    }
    const Py_ssize_t nj = a[0].n0 + 1;
    if (nj < 2 || nj > 100000 || ee_joint < 0 || ee_joint >= nj) {
        PyErr_SetString(PyExc_ValueError, "values: 1 to 99999 joints; ee_joint one of them or 0");
        return NULL;
    }
    sa_rb_model *m = PyMem_Calloc(1, sizeof(sa_rb_model));
    int *topo = PyMem_Calloc((size_t)(4 * (nj - 1)), sizeof(int));
    if (m == NULL || topo == NULL ||
        (m->joint = PyMem_Calloc((size_t)nj, sizeof(sa_rb_joint))) == NULL ||
        (m->work = PyMem_Calloc((size_t)nj, sizeof(sa_rb_state))) == NULL ||
        (m->arm_joint = PyMem_Calloc((size_t)nj, sizeof(int))) == NULL ||
        (m->armature = PyMem_Calloc((size_t)a[2].n0 + 1, sizeof(double))) == NULL) {
        PyMem_Free(topo);
        rb_free(m);
        return PyErr_NoMemory();
    }
    m->nj = (int)nj;
    m->ee_joint = (int)ee_joint;
    if (get_ints(args[0], "joints", topo, 4 * (nj - 1), &len) < 0 ||
        (len != 4 * (nj - 1) &&
         (PyErr_SetString(PyExc_ValueError, "joints: expected 4 ints per row of values"), 1)) ||
        get_ints(args[4], "arm", m->arm_joint, nj, &len) < 0) {
        PyMem_Free(topo);
        rb_free(m);
        return NULL;
    }
    m->n_arm = (int)len;
    const sa_cmat values = cmat(&a[0]);
    const sa_cvec gravity = cvec(&a[1]), armature = cvec(&a[2]), ee = cvec(&a[3]);
    for (Py_ssize_t j = 1; j < nj; j++) {
        sa_rb_joint *jt = &m->joint[j];
        const int *t = &topo[4 * (j - 1)];
        jt->parent = t[0];
        jt->kind = t[1];
        jt->iq = t[2];
        jt->iv = t[3];
        double *dst[6] = {jt->R, jt->p, jt->axis, &jt->mass, jt->lever, jt->Ic};
        const int size[6] = {9, 3, 3, 1, 3, 6};
        for (int k = 0, c = 0; k < 6; k++) {
            for (int i = 0; i < size[k]; i++, c++) {
                dst[k][i] = SA_AT2(values, j - 1, c);
            }
        }
    }
    PyMem_Free(topo);
    for (int i = 0; i < 3; i++) {
        m->gravity[i] = SA_AT(gravity, i);
    }
    for (int i = 0; i < 9; i++) {
        m->ee_R[i] = SA_AT(ee, i);
    }
    for (int i = 0; i < 3; i++) {
        m->ee_p[i] = SA_AT(ee, 9 + i);
    }
    const char *error = sa_rb_setup(m);
    if (error == NULL && m->nv != armature.n) {
        error = "armature: expected nv entries";
    }
    if (error != NULL) {
        rb_free(m);
        PyErr_Format(PyExc_ValueError, "rigid_body_model: %s", error);
        return NULL;
    }
    for (Py_ssize_t i = 0; i < armature.n; i++) {
        m->armature[i] = SA_AT(armature, i);
    }
    PyObject *capsule = PyCapsule_New(m, RB_CAPSULE, rb_capsule_free);
    if (capsule == NULL) {
        rb_free(m);
    }
    return capsule;
}

static sa_rb_model *rb_model(PyObject *obj)
{
    return PyCapsule_CheckExact(obj) ? PyCapsule_GetPointer(obj, RB_CAPSULE)
                                     : (PyErr_SetString(PyExc_TypeError,
                                                        "model: expected a rigid_body_model"),
                                        NULL);
}

PyDoc_STRVAR(rigid_body_arm_terms_doc,
"rigid_body_arm_terms(model, q, ee_point, com, J, g, R) -> None\n\n"
"At q (nq,), in place: ee_point (3,) the end-effector frame's origin and com (3,) the centre of\n"
"gravity, world [m]; J (6, n_arm) the frame's Jacobian, world axes (linear [m/rad] then\n"
"angular, arm columns); g (n_arm,) the arm's gravity torques [N m]; R (3, 3) the frame's\n"
"orientation (world from frame). References: pin.updateFramePlacement, pin.centerOfMass,\n"
"pin.computeFrameJacobian (LOCAL_WORLD_ALIGNED), pin.computeGeneralizedGravity.");

static PyObject *rigid_body_arm_terms(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("rigid_body_arm_terms", 7);
    sa_rb_model *m = rb_model(args[0]);
    if (m == NULL) {
        return NULL;
    }
    if (m->ee_joint == 0) {
        PyErr_SetString(PyExc_ValueError, "model: built without an end-effector frame");
        return NULL;
    }
    Arr a[6] = {0}; /* q, ee_point, com, J, g, R */
    if (bind(args[1], &a[0], "q", 1, m->nq, -1, 0, 'd') < 0 ||
        bind(args[2], &a[1], "ee_point", 1, 3, -1, 1, 'd') < 0 ||
        bind(args[3], &a[2], "com", 1, 3, -1, 1, 'd') < 0 ||
        bind(args[4], &a[3], "J", 2, 6, m->n_arm, 1, 'd') < 0 ||
        bind(args[5], &a[4], "g", 1, m->n_arm, -1, 1, 'd') < 0 ||
        bind(args[6], &a[5], "R", 2, 3, 3, 1, 'd') < 0) {
        return NULL;
    }
    sa_rb_arm_terms(m, cvec(&a[0]), vec(&a[1]), vec(&a[2]), mat(&a[3]), vec(&a[4]),
                    mat(&a[5]));
    Py_RETURN_NONE;
}

PyDoc_STRVAR(rigid_body_arm_dynamics_doc,
"rigid_body_arm_dynamics(model, q, dq, M, n) -> None\n\n"
"At (q (nq,), dq (nv,)), in place: the arm rows and columns of M (nv, nv) [kg m^2, kg m, kg]\n"
"with the armature, both triangles (and the rows and columns of the joints the arm carries;\n"
"the other entries left as they are); n (nv,) = C dq + g [N, N m]. References: pin.crba,\n"
"pin.nonLinearEffects.");

static PyObject *rigid_body_arm_dynamics(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("rigid_body_arm_dynamics", 5);
    sa_rb_model *m = rb_model(args[0]);
    if (m == NULL) {
        return NULL;
    }
    Arr a[4] = {0}; /* q, dq, M, n */
    if (bind(args[1], &a[0], "q", 1, m->nq, -1, 0, 'd') < 0 ||
        bind(args[2], &a[1], "dq", 1, m->nv, -1, 0, 'd') < 0 ||
        bind(args[3], &a[2], "M", 2, m->nv, m->nv, 1, 'd') < 0 ||
        bind(args[4], &a[3], "n", 1, m->nv, -1, 1, 'd') < 0) {
        return NULL;
    }
    sa_rb_arm_dynamics(m, cvec(&a[0]), cvec(&a[1]), mat(&a[2]), vec(&a[3]));
    Py_RETURN_NONE;
}

/* ---------------------------------------------------------------------------------------- */

/* Bind `obj` as a C-contiguous array of `ndim` dims (as bind), for the base-rate kernels that
 * read rows of bytes or doubles in place. */
static int bind_contiguous(PyObject *obj, Arr *a, const char *name, int ndim, Py_ssize_t n0,
                           Py_ssize_t n1, char fmt)
{
    if (bind(obj, a, name, ndim, n0, n1, 0, fmt) < 0) {
        return -1;
    }
    if (!PyArray_IS_C_CONTIGUOUS((PyArrayObject *)obj)) {
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous array", name);
        return -1;
    }
    return 0;
}

PyDoc_STRVAR(null_directions_doc,
"null_directions(guess, gram) -> (x, pivots)\n\n"
"For each set of points: the unit direction from two steps of inverse iteration on its Gram\n"
"matrix (gram (m, d d), row-major, shifted by 1e-13 of its trace), from guess (m, d); and the\n"
"Cholesky pivots relative to the trace. New (m, d) arrays; 1 <= d <= 7; C-contiguous inputs.\n"
"Base rate: releases the GIL. Reference: steadyarm.stabilizer.perturbed_hull.null_directions'\n"
"NumPy code (the same operations in the same order: the same digits).");

static PyObject *null_directions(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("null_directions", 2);
    Arr a[2] = {0}; /* guess, gram */
    if (bind_contiguous(args[0], &a[0], "guess", 2, -1, -1, 'd') < 0) {
        return NULL;
    }
    const Py_ssize_t m = a[0].n0, d = a[0].n1;
    if (d < 1 || d > SA_REFIT_MAXD) {
        PyErr_Format(PyExc_ValueError, "guess: 1 to %d columns, got %zd", SA_REFIT_MAXD, d);
        return NULL;
    }
    if (bind_contiguous(args[1], &a[1], "gram", 2, m, d * d, 'd') < 0) {
        return NULL;
    }
    npy_intp shape[2] = {m, d};
    PyObject *x = PyArray_SimpleNew(2, shape, NPY_DOUBLE);
    PyObject *pivots = PyArray_SimpleNew(2, shape, NPY_DOUBLE);
    if (x == NULL || pivots == NULL) {
        Py_XDECREF(x);
        Py_XDECREF(pivots);
        return NULL;
    }
    double *xp = PyArray_DATA((PyArrayObject *)x), *pp = PyArray_DATA((PyArrayObject *)pivots);
    Py_BEGIN_ALLOW_THREADS
    sa_null_directions(m, (int)d, (const double *)a[0].buf, (const double *)a[1].buf, xp, pp);
    Py_END_ALLOW_THREADS
    return Py_BuildValue("(NN)", x, pivots);
}

#define RANK_MAX_GROUPS 16

PyDoc_STRVAR(face_rank_doc,
"face_rank(G, V, sizes, loaded, tol, rel) -> ndarray\n\n"
"For each row a of H: whether its face of sum_s f_s conv(G_s) + cone(union G_s) has rank 5\n"
"(second smallest Gram eigenvalue above rel times the largest). G (sum sizes, 6): the groups'\n"
"generators in order; V (m, sum sizes): the values H @ G_s.T side by side; sizes, loaded: ints\n"
"per group (up to 16; loaded: f_s > 0); tol: how close to the maximum counts as maximising.\n"
"A new (m,) int8 array: 1 rank 5, 0 not, -1 undecided (within 1e-3 of the threshold, or not\n"
"finite: the caller decides those). C-contiguous inputs; releases the GIL. Reference:\n"
"steadyarm.stabilizer.wrench_polyhedron.face_rank_filter's NumPy code.");

static PyObject *face_rank(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("face_rank", 6);
    Arr a[2] = {0}; /* G, V */
    int sizes[RANK_MAX_GROUPS], loaded[RANK_MAX_GROUPS];
    Py_ssize_t ns, nl;
    double tol, rel;
    if (bind_contiguous(args[0], &a[0], "G", 2, -1, SA_RANK_DIM, 'd') < 0 ||
        bind_contiguous(args[1], &a[1], "V", 2, -1, a[0].n0, 'd') < 0 ||
        get_ints(args[2], "sizes", sizes, RANK_MAX_GROUPS, &ns) < 0 ||
        get_ints(args[3], "loaded", loaded, RANK_MAX_GROUPS, &nl) < 0 ||
        get_double(args[4], &tol, "tol") < 0 || get_double(args[5], &rel, "rel") < 0) {
        return NULL;
    }
    Py_ssize_t total = 0;
    for (Py_ssize_t s = 0; s < ns; s++) {
        if (sizes[s] < 1) {
            PyErr_SetString(PyExc_ValueError, "sizes: every group needs a generator");
            return NULL;
        }
        total += sizes[s];
    }
    if (nl != ns || total != a[0].n0) {
        PyErr_SetString(PyExc_ValueError,
                        "sizes, loaded: one each per group, sizes summing to G's rows");
        return NULL;
    }
    npy_intp shape[1] = {a[1].n0};
    PyObject *keep = PyArray_SimpleNew(1, shape, NPY_INT8);
    if (keep == NULL) {
        return NULL;
    }
    signed char *kp = PyArray_DATA((PyArrayObject *)keep);
    Py_BEGIN_ALLOW_THREADS
    sa_face_rank(a[1].n0, (int)ns, sizes, loaded, (const double *)a[0].buf,
                 (const double *)a[1].buf, tol, rel, kp);
    Py_END_ALLOW_THREADS
    return keep;
}

PyDoc_STRVAR(first_rows_doc,
"first_rows(R) -> ndarray\n\n"
"The index of the first occurrence of each distinct row of R (m, k) float64 (C-contiguous;\n"
"rows compared byte for byte), ascending: a new int64 array, np.sort of the indices\n"
"np.unique(R viewed as void rows, return_index=True) returns. Releases the GIL.");

static PyObject *first_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("first_rows", 1);
    Arr a = {0};
    if (bind_contiguous(args[0], &a, "R", 2, -1, -1, 'd') < 0) {
        return NULL;
    }
    const Py_ssize_t m = a.n0, k = a.n1;
    if (k < 1 || k > INT_MAX) {
        PyErr_SetString(PyExc_ValueError, "R: expected at least one column");
        return NULL;
    }
    const size_t words = sa_first_rows_table(m) + (size_t)m;
    int64_t *work = PyMem_RawMalloc(words * sizeof(int64_t));
    if (work == NULL) {
        return PyErr_NoMemory();
    }
    int64_t *first = work + sa_first_rows_table(m);
    Py_ssize_t count;
    Py_BEGIN_ALLOW_THREADS
    count = sa_first_rows(m, (int)k, (const double *)a.buf, work, first);
    Py_END_ALLOW_THREADS
    npy_intp shape[1] = {count};
    PyObject *out = PyArray_SimpleNew(1, shape, NPY_INT64);
    if (out != NULL) {
        memcpy(PyArray_DATA((PyArrayObject *)out), first, (size_t)count * sizeof(int64_t));
    }
    PyMem_RawFree(work);
    return out;
}

PyDoc_STRVAR(ridges_paired_doc,
"ridges_paired(simplices) -> bool\n\n"
"Whether every ridge (a simplex's vertices less one) of the triangulated hull simplices (m, d)\n"
"int32, C-contiguous, vertex indices 0..63 (Qhull's) lies in an even number of simplices.\n"
"Releases the GIL. Reference: steadyarm.stabilizer.perturbed_hull.closed's NumPy code.");

static PyObject *ridges_paired(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("ridges_paired", 1);
    if (!PyArray_Check(args[0])) {
        PyErr_SetString(PyExc_TypeError, "simplices: expected an array");
        return NULL;
    }
    PyArrayObject *arr = (PyArrayObject *)args[0];
    if (PyArray_TYPE(arr) != NPY_INT32 || !PyArray_ISNOTSWAPPED(arr) ||
        !PyArray_IS_C_CONTIGUOUS(arr) || PyArray_NDIM(arr) != 2) {
        PyErr_SetString(PyExc_TypeError, "simplices: expected a C-contiguous 2-D int32 array");
        return NULL;
    }
    const Py_ssize_t m = PyArray_DIM(arr, 0), d = PyArray_DIM(arr, 1);
    if (d < 1 || d > 64) {
        PyErr_SetString(PyExc_ValueError, "simplices: 1 to 64 vertices a simplex");
        return NULL;
    }
    uint64_t *table = PyMem_RawMalloc(sa_first_rows_table(m * d) * sizeof(uint64_t));
    if (table == NULL) {
        return PyErr_NoMemory();
    }
    int paired;
    Py_BEGIN_ALLOW_THREADS
    paired = sa_ridges_paired(m, (int)d, (const int32_t *)PyArray_DATA(arr), table);
    Py_END_ALLOW_THREADS
    PyMem_RawFree(table);
    if (paired < 0) {
        PyErr_SetString(PyExc_ValueError, "simplices: vertex indices 0 to 63");
        return NULL;
    }
    return PyBool_FromLong(paired);
}

PyDoc_STRVAR(row_max_doc,
"row_max(A, B) -> ndarray\n\n"
"The largest entry of each row of A @ B.T: A (m, k), B (n >= 1, k) float64, C-contiguous; a new\n"
"(m,) array. Sums in order of k (not BLAS's: equal to roundoff). Releases the GIL.");

static PyObject *row_max(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    CHECK_NARGS("row_max", 2);
    Arr a[2] = {0};
    if (bind_contiguous(args[0], &a[0], "A", 2, -1, -1, 'd') < 0 ||
        bind_contiguous(args[1], &a[1], "B", 2, -1, a[0].n1, 'd') < 0) {
        return NULL;
    }
    const Py_ssize_t m = a[0].n0, n = a[1].n0, k = a[0].n1;
    if (n < 1 || k < 1 || k > INT_MAX) {
        PyErr_SetString(PyExc_ValueError, "B: expected at least one row and one column");
        return NULL;
    }
    double *BT = PyMem_RawMalloc((size_t)(n * k) * sizeof(double));
    if (BT == NULL) {
        return PyErr_NoMemory();
    }
    npy_intp shape[1] = {m};
    PyObject *out = PyArray_SimpleNew(1, shape, NPY_DOUBLE);
    if (out != NULL) {
        double *op = PyArray_DATA((PyArrayObject *)out);
        Py_BEGIN_ALLOW_THREADS
        sa_row_max(m, n, (int)k, (const double *)a[0].buf, (const double *)a[1].buf, BT, op);
        Py_END_ALLOW_THREADS
    }
    PyMem_RawFree(BT);
    return out;
}

static PyMethodDef methods[] = {
    {"tick_input_check", (PyCFunction)(void (*)(void))tick_input_check, METH_FASTCALL,
     tick_input_check_doc},
    {"momentum_reset", (PyCFunction)(void (*)(void))momentum_reset, METH_FASTCALL,
     momentum_reset_doc},
    {"momentum_step", (PyCFunction)(void (*)(void))momentum_step, METH_FASTCALL,
     momentum_step_doc},
    {"latch_update", (PyCFunction)(void (*)(void))latch_update, METH_FASTCALL, latch_update_doc},
    {"joint_stop_filter", (PyCFunction)(void (*)(void))joint_stop_filter, METH_FASTCALL,
     joint_stop_filter_doc},
    {"rate_filter", (PyCFunction)(void (*)(void))rate_filter, METH_FASTCALL, rate_filter_doc},
    {"task_limit", (PyCFunction)(void (*)(void))task_limit, METH_FASTCALL, task_limit_doc},
    {"torque_rows", (PyCFunction)(void (*)(void))torque_rows, METH_FASTCALL, torque_rows_doc},
    {"segment_point", (PyCFunction)(void (*)(void))segment_point, METH_FASTCALL,
     segment_point_doc},
    {"free_motion_limit", (PyCFunction)(void (*)(void))free_motion_limit, METH_FASTCALL,
     free_motion_limit_doc},
    {"euclidean_adjust", (PyCFunction)(void (*)(void))euclidean_adjust, METH_FASTCALL,
     euclidean_adjust_doc},
    {"euclidean_limit", (PyCFunction)(void (*)(void))euclidean_limit, METH_FASTCALL,
     euclidean_limit_doc},
    {"coplanar_facets", (PyCFunction)(void (*)(void))coplanar_facets, METH_FASTCALL,
     coplanar_facets_doc},
    {"null_directions", (PyCFunction)(void (*)(void))null_directions, METH_FASTCALL,
     null_directions_doc},
    {"face_rank", (PyCFunction)(void (*)(void))face_rank, METH_FASTCALL, face_rank_doc},
    {"first_rows", (PyCFunction)(void (*)(void))first_rows, METH_FASTCALL, first_rows_doc},
    {"row_max", (PyCFunction)(void (*)(void))row_max, METH_FASTCALL, row_max_doc},
    {"ridges_paired", (PyCFunction)(void (*)(void))ridges_paired, METH_FASTCALL,
     ridges_paired_doc},
    {"rigid_body_model", (PyCFunction)(void (*)(void))rigid_body_model, METH_FASTCALL,
     rigid_body_model_doc},
    {"rigid_body_arm_terms", (PyCFunction)(void (*)(void))rigid_body_arm_terms, METH_FASTCALL,
     rigid_body_arm_terms_doc},
    {"rigid_body_arm_dynamics", (PyCFunction)(void (*)(void))rigid_body_arm_dynamics,
     METH_FASTCALL, rigid_body_arm_dynamics_doc},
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
    name_request = PyUnicode_InternFromString("request");
    name_active = PyUnicode_InternFromString("active");
    if (name_request == NULL || name_active == NULL) {
        return NULL;
    }
    return PyModule_Create(&module);
}
