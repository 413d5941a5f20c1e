/*
 * Compiled kernels for the 1 kHz arm limiter.
 *
 * Each kernel is the exact arithmetic of a NumPy reference in the package (named in its
 * docstring); tests run both on the same inputs and compare. They exist because the 1 kHz tick
 * is made of many tiny array operations, each of which costs NumPy a microsecond or more of call
 * overhead: here one call does the whole step. Arrays are read through the buffer protocol
 * (float64, any strides), so NumPy views and Pinocchio's arrays go in without copies.
 *
 * No kernel allocates on the heap or keeps state: buffers passed as "out" are written in place.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define MAXN 6       /* the square-Jacobian kernels handle up to 6 arm joints */
#define MAXROWS 4096 /* rows of a stance's base set the kernels take; more: the NumPy code */

typedef struct {
    Py_buffer view;
    const char *buf;
    Py_ssize_t n0, n1, s0, s1;
    int held;
} Arr;

/* Bind `obj` as a float64 (or bool, fmt '?') array of `ndim` dims; n0/n1 < 0: any size. */
static int bind(PyObject *obj, Arr *a, const char *name, int ndim, Py_ssize_t n0, Py_ssize_t n1,
                int writable, char fmt)
{
    a->held = 0;
    int flags = writable ? PyBUF_RECORDS : PyBUF_RECORDS_RO;
    if (PyObject_GetBuffer(obj, &a->view, flags) < 0) {
        PyErr_Format(PyExc_TypeError, "%s: expected a%s array", name,
                     writable ? " writable" : "n");
        return -1;
    }
    a->held = 1;
    Py_ssize_t want_size = fmt == '?' ? 1 : 8;
    const char *f = a->view.format;
    if (f && (f[0] == '<' || f[0] == '=' || f[0] == '@')) {
        f++;
    }
    if (a->view.itemsize != want_size || !f || f[0] != fmt || f[1] != '\0') {
        PyErr_Format(PyExc_TypeError, "%s: expected %s items", name,
                     fmt == '?' ? "bool" : "float64");
        return -1;
    }
    if (a->view.ndim != ndim) {
        PyErr_Format(PyExc_ValueError, "%s: expected %d dimensions, got %d", name, ndim,
                     a->view.ndim);
        return -1;
    }
    a->buf = (const char *)a->view.buf;
    a->n0 = a->view.shape[0];
    a->s0 = a->view.strides[0];
    a->n1 = ndim == 2 ? a->view.shape[1] : 1;
    a->s1 = ndim == 2 ? a->view.strides[1] : 0;
    if ((n0 >= 0 && a->n0 != n0) || (ndim == 2 && n1 >= 0 && a->n1 != n1)) {
        PyErr_Format(PyExc_ValueError, "%s: wrong shape", name);
        return -1;
    }
    return 0;
}

static void release(Arr *arrs, int k)
{
    for (int i = 0; i < k; i++) {
        if (arrs[i].held) {
            PyBuffer_Release(&arrs[i].view);
            arrs[i].held = 0;
        }
    }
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
    *x = PyLong_AsSsize_t(o);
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
            release(a + 1, i);
            return NULL;
        }
        total += a[i].n0;
    }
    if (bind(args[0], &a[0], names[0], 1, total, -1, 0, 'd') < 0 || a[1].n0 < 7) {
        if (!PyErr_Occurred()) {
            PyErr_SetString(PyExc_ValueError, "q: expected at least 7 entries");
        }
        release(a, 5);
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
    release(a, 5);
    return PyBool_FromLong(ok);
}

/* ---------------------------------------------------------------------------------------- */

/* p = M[lo:lo+n] dq and beta = g[lo:lo+n] - C[:, lo:lo+n]^T dq; M is read from its upper
 * triangle, so a crba that fills only that triangle is fine. */
static void momentum_terms(const Arr *M, const Arr *C, const Arr *g, const Arr *dq,
                           Py_ssize_t lo, Py_ssize_t n, double *p, double *beta)
{
    Py_ssize_t nv = dq->n0;
    for (Py_ssize_t i = 0; i < n; i++) {
        Py_ssize_t r = lo + i;
        double sp = 0.0, sc = 0.0;
        for (Py_ssize_t j = 0; j < nv; j++) {
            double v = A1(*dq, j);
            sp += (j < r ? A2(*M, j, r) : A2(*M, r, j)) * v;
            sc += A2(*C, j, r) * v;
        }
        p[i] = sp;
        beta[i] = A1(*g, r) - sc;
    }
}

static int bind_dynamics(PyObject *const *args, Arr *a, Py_ssize_t *lo, Py_ssize_t n)
{
    /* args: M, C, g, dq, lo */
    if (bind(args[3], &a[3], "dq", 1, -1, -1, 0, 'd') < 0) {
        return -1;
    }
    Py_ssize_t nv = a[3].n0;
    if (bind(args[0], &a[0], "M", 2, nv, nv, 0, 'd') < 0 ||
        bind(args[1], &a[1], "C", 2, nv, nv, 0, 'd') < 0 ||
        bind(args[2], &a[2], "g", 1, nv, -1, 0, 'd') < 0 || get_index(args[4], lo, "lo") < 0) {
        return -1;
    }
    if (*lo < 0 || *lo + n > nv) {
        PyErr_SetString(PyExc_ValueError, "lo: the arm rows lo..lo+n must lie inside nv");
        return -1;
    }
    return 0;
}

PyDoc_STRVAR(momentum_reset_doc,
"momentum_reset(M, C, g, dq, lo, p, beta) -> None\n\n"
"Writes the arm rows lo..lo+n of p = M dq [N m s] and beta = g - C^T dq [N m] into p and beta\n"
"(n = len(p)). Reference: MomentumObserver._momentum_and_beta.");

static PyObject *momentum_reset(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("momentum_reset", 7);
    Arr a[7] = {0};
    Py_ssize_t lo;
    if (bind(args[5], &a[5], "p", 1, -1, -1, 1, 'd') < 0) {
        release(a, 7);
        return NULL;
    }
    Py_ssize_t n = a[5].n0;
    if (bind(args[6], &a[6], "beta", 1, n, -1, 1, 'd') < 0 || bind_dynamics(args, a, &lo, n) < 0) {
        release(a, 7);
        return NULL;
    }
    double p[64], beta[64];
    if (n > 64) {
        release(a, 7);
        PyErr_SetString(PyExc_ValueError, "p: at most 64 arm joints");
        return NULL;
    }
    momentum_terms(&a[0], &a[1], &a[2], &a[3], lo, n, p, beta);
    for (Py_ssize_t i = 0; i < n; i++) {
        A1(a[5], i) = p[i];
        A1(a[6], i) = beta[i];
    }
    release(a, 7);
    Py_RETURN_NONE;
}

PyDoc_STRVAR(momentum_step_doc,
"momentum_step(M, C, g, dq, lo, tau, dt, gain, p, beta, r) -> None\n\n"
"One step of the generalized momentum observer on the arm rows lo..lo+n, in place:\n"
"tau_ext = (p_k - p_{k-1})/dt - tau + (beta_{k-1} + beta_k)/2 and\n"
"r += (1 - exp(-gain dt)) (tau_ext - r); p and beta become this step's values.\n"
"Reference: MomentumObserver._update.");

static PyObject *momentum_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("momentum_step", 11);
    Arr a[11] = {0};
    Py_ssize_t lo;
    double dt;
    if (bind(args[8], &a[8], "p", 1, -1, -1, 1, 'd') < 0) {
        release(a, 11);
        return NULL;
    }
    Py_ssize_t n = a[8].n0;
    if (n > 64 || bind(args[9], &a[9], "beta", 1, n, -1, 1, 'd') < 0 ||
        bind(args[10], &a[10], "r", 1, n, -1, 1, 'd') < 0 ||
        bind(args[5], &a[5], "tau", 1, n, -1, 0, 'd') < 0 ||
        bind(args[7], &a[7], "gain", 1, n, -1, 0, 'd') < 0 || get_double(args[6], &dt, "dt") < 0 ||
        bind_dynamics(args, a, &lo, n) < 0) {
        if (!PyErr_Occurred()) {
            PyErr_SetString(PyExc_ValueError, "p: at most 64 arm joints");
        }
        release(a, 11);
        return NULL;
    }
    double p[64], beta[64];
    momentum_terms(&a[0], &a[1], &a[2], &a[3], lo, n, p, beta);
    for (Py_ssize_t i = 0; i < n; i++) {
        double tau_ext = (p[i] - A1(a[8], i)) / dt - A1(a[5], i) + 0.5 * (A1(a[9], i) + beta[i]);
        double alpha = 1.0 - exp(-A1(a[7], i) * dt);
        A1(a[10], i) += alpha * (tau_ext - A1(a[10], i));
        A1(a[8], i) = p[i];
        A1(a[9], i) = beta[i];
    }
    release(a, 11);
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
        release(a, 5);
        return NULL;
    }
    Py_ssize_t n = a[0].n0;
    int has_collision = args[3] != Py_None;
    if (bind(args[1], &a[1], "contact_on", 1, n, -1, 0, 'd') < 0 ||
        bind(args[2], &a[2], "contact_off", 1, n, -1, 0, 'd') < 0 ||
        (has_collision && bind(args[3], &a[3], "collision", 1, n, -1, 0, 'd') < 0) ||
        bind(args[4], &a[4], "latched", 1, n, -1, 1, '?') < 0) {
        release(a, 5);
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
    release(a, 5);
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
static int pose_bind(PyObject *const *args, Pose *P)
{
    if (bind(args[0], &P->H, "H", 2, -1, 6, 0, 'd') < 0) {
        return -1;
    }
    P->m = P->H.n0;
    if (P->H.s1 != 8 || P->H.s0 != 48 || P->m > MAXROWS) {
        PyErr_SetString(PyExc_ValueError, "H: expected a C-contiguous (m, 6) array, m <= 4096");
        return -1;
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

static void pose_release(Pose *P)
{
    Arr *all[9] = {&P->H, &P->h, &P->sign, &P->J, &P->ee, &P->com, &P->ref, &P->mg, &P->g};
    for (int i = 0; i < 9; i++) {
        release(all[i], 1);
    }
}

PyDoc_STRVAR(task_limit_doc,
"task_limit(H, h, sign, J, ee_point, com, reference, mg, g, request, limits, fraction, tau)\n"
"    -> (s, margin, g_inside) or None\n\n"
"The task-preserving limit tau = g + s (request - g) on the rows H S(p_e - o) N of the model,\n"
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
    int st = pose_bind(args, &P);
    if (st < 0 || bind(args[9], &x[0], "request", 1, 6, -1, 0, 'd') < 0 ||
        bind(args[10], &x[1], "limits", 1, 6, -1, 0, 'd') < 0 ||
        get_double(args[11], &fraction, "fraction") < 0 ||
        bind(args[12], &x[2], "tau", 1, 6, -1, 1, 'd') < 0) {
        pose_release(&P);
        release(x, 3);
        return NULL;
    }
    if (st == 0) {
        pose_release(&P);
        release(x, 3);
        Py_RETURN_NONE;
    }
    const int n = 6;
    double d[6], u[6], G[36];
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
    for (int i = 0; i < 6; i++) { /* G = SN SN^T: row norms of H S N are sqrt(H_i G H_i^T) */
        for (int k = i; k < 6; k++) {
            double s = 0.0;
            for (int j = 0; j < n; j++) {
                s += P.SN[i * 6 + j] * P.SN[k * 6 + j];
            }
            G[i * 6 + k] = s;
            G[k * 6 + i] = s;
        }
    }
    /* one pass over the rows: their value along d, slack at g and norm; then the scale */
    static double ad[MAXROWS], slack[MAXROWS], norm[MAXROWS];
    double s = 1.0, min_slack = INFINITY;
    const double *H = (const double *)P.H.buf;
    for (Py_ssize_t i = 0; i < P.m; i++) {
        const double *hr = H + 6 * i;
        double a = 0.0, pg = 0.0, q = 0.0;
        for (int k = 0; k < 6; k++) {
            a += hr[k] * u[k];
            pg += hr[k] * P.wg[k];
            double gk = 0.0;
            for (int l = 0; l < 6; l++) {
                gk += G[k * 6 + l] * hr[l];
            }
            q += hr[k] * gk;
        }
        double sl = fraction * (A1(P.h, i) + A1(P.sign, i) * pg);
        ad[i] = a;
        slack[i] = sl;
        norm[i] = q > 1e-24 ? sqrt(q) : 1e-12;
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
    for (Py_ssize_t i = 0; i < P.m; i++) {
        double v = (s * ad[i] - slack[i]) / norm[i];
        margin = v > margin ? v : margin;
    }
    pose_release(&P);
    release(x, 3);
    return Py_BuildValue("(ddO)", s, margin, g_inside ? Py_True : Py_False);
}

PyDoc_STRVAR(torque_rows_doc,
"torque_rows(H, h, sign, J, ee_point, com, reference, mg, g, fraction, A, b, N) -> bool\n\n"
"Writes the base rows of the model at this pose into the first m rows of A (unit rows) and b,\n"
"scaled by fraction about g, and the wrench map N = (J^T)^-1 into N. False (nothing written)\n"
"when J^T is singular or ill-conditioned. Reference: TorqueRows.update.");

static PyObject *torque_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("torque_rows", 13);
    Pose P;
    memset(&P, 0, sizeof P);
    Arr x[3] = {0}; /* A, b, N */
    double fraction;
    int st = pose_bind(args, &P);
    if (st < 0 || get_double(args[9], &fraction, "fraction") < 0 ||
        bind(args[10], &x[0], "A", 2, -1, 6, 1, 'd') < 0 ||
        bind(args[11], &x[1], "b", 1, x[0].n0, -1, 1, 'd') < 0 ||
        bind(args[12], &x[2], "N", 2, 6, 6, 1, 'd') < 0) {
        pose_release(&P);
        release(x, 3);
        return NULL;
    }
    if (x[0].n0 < P.m) {
        pose_release(&P);
        release(x, 3);
        PyErr_SetString(PyExc_ValueError, "A: fewer rows than H");
        return NULL;
    }
    if (st == 0) {
        pose_release(&P);
        release(x, 3);
        Py_RETURN_FALSE;
    }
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
        A1(x[1], i) = (ag + fraction * (A1(P.h, i) + A1(P.sign, i) * pg)) * inv;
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
    pose_release(&P);
    release(x, 3);
    Py_RETURN_TRUE;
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
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "steadyarm._kernels",
    "Compiled kernels of the 1 kHz arm limiter; see steadyarm.kernels.", -1, methods,
};

PyMODINIT_FUNC PyInit__kernels(void)
{
    return PyModule_Create(&module);
}
