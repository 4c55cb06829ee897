/* The level-1 assembly and post-processing of QPResolver's direct path, compiled (an optional extension).
 *
 * The same equations as the pure-Python direct path (wbqp/control/qp/resolver.py, QPResolver._solve_direct), which
 * stays the reference and the fallback when this module is not built:
 *
 *   frame task      A = W J[:, cols]  (W diagonal: w_i J_i),  b_neg = -W v,
 *                   H = A^T A + reg,  f = A^T b_neg                                (problem.py, frame_task.py)
 *   bounds          velocity limits then position limits, by precedence:
 *                   lower = (q_min - q) gain/dt, upper = (q_max - q) gain/dt,
 *                   a = max(lower, v_lo), b = min(upper, v_hi);  where a > b: ub = max(b, v_lo), lb = min(a, ub)
 *                   (problem.py: VelocityPositionBounds / intersect_bounds)
 *   base rows       |c xd + s yd| <= vx_max, |-s xd + c yd| <= vy_max             (velocity_limit.py)
 *   damper rows     one per point within d_i, G = [-(R n)^T, n_x c_y - n_y c_x],
 *                   h = xi (d - d_s) / (d_i - d_s)                                 (base_obstacle_damper.py,
 *                                                                                    _few_point_rows)
 *   finish          x clipped into [lb, ub]; a bound / row is active when its DAQP multiplier is nonzero or its
 *                   slack is within active_tol                                     (resolver.py)
 *
 * No allocation per tick: every buffer is a numpy array of the resolver, held here for the kernel's life. The
 * kernel declines (returns a flag) whatever the Python code handles with its general branches: non-finite inputs,
 * a point on or inside a rectangle footprint, more points than rows.
 *
 * Only the CPython buffer protocol is used (no numpy headers at build time).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

typedef struct {
    PyObject_HEAD
    Py_buffer bufs[12];
    int nbufs;
    double *H, *f, *lb, *ub, *C, *cu, *reg, *W, *vlo, *vhi, *qmin, *qmax;
    Py_ssize_t n, m, col0;
    int diag, base_rows, damper, kind, max_rows;
    double gain, vx_max, vy_max, hx, hy, radius, cx, cy, d_s, d_i, xi;
} Kernel;

enum { B_H, B_F, B_LB, B_UB, B_C, B_CU, B_REG, B_W, B_VLO, B_VHI, B_QMIN, B_QMAX };

static void Kernel_dealloc(Kernel *self) {
    for (int i = 0; i < self->nbufs; i++) PyBuffer_Release(&self->bufs[i]);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* A C-contiguous float64 buffer of exactly `count` elements, held by the kernel. */
static double *hold(Kernel *self, PyObject *obj, Py_ssize_t count, const char *name, int writable) {
    Py_buffer *b = &self->bufs[self->nbufs];
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, b, flags) < 0) return NULL;
    self->nbufs++;
    if (b->itemsize != 8 || b->format == NULL || strcmp(b->format, "d") != 0 || b->len != count * 8) {
        PyErr_Format(PyExc_ValueError, "kernel: %s must be a C-contiguous float64 array of %zd values", name, count);
        return NULL;
    }
    return (double *)b->buf;
}

static int Kernel_init(Kernel *self, PyObject *args, PyObject *kwds) {
    PyObject *o[12];
    static char *kw[] = {"H", "f", "lb", "ub", "C", "cu", "reg", "W", "v_lo", "v_hi", "q_min", "q_max",
                         "col0", "diag", "gain", "base_rows", "vx_max", "vy_max", "damper", "kind", "hx", "hy",
                         "radius", "cx", "cy", "d_s", "d_i", "xi", "max_rows", NULL};
    Py_ssize_t col0;
    if (self->nbufs) {
        PyErr_SetString(PyExc_RuntimeError, "kernel: already initialised");
        return -1;
    }
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OOOOOOOOOOOOnpdiddpiddddddddi", kw, &o[0], &o[1], &o[2], &o[3],
                                     &o[4], &o[5], &o[6], &o[7], &o[8], &o[9], &o[10], &o[11], &col0,
                                     &self->diag, &self->gain, &self->base_rows, &self->vx_max, &self->vy_max,
                                     &self->damper, &self->kind, &self->hx, &self->hy, &self->radius, &self->cx,
                                     &self->cy, &self->d_s, &self->d_i, &self->xi, &self->max_rows))
        return -1;
    Py_buffer probe;
    if (PyObject_GetBuffer(o[B_F], &probe, PyBUF_SIMPLE) < 0) return -1;
    Py_ssize_t n = probe.len / 8;
    PyBuffer_Release(&probe);
    if (PyObject_GetBuffer(o[B_CU], &probe, PyBUF_SIMPLE) < 0) return -1;
    Py_ssize_t m = probe.len / 8;
    PyBuffer_Release(&probe);
    self->n = n;
    self->m = m;
    self->col0 = col0;
    if (!(self->H = hold(self, o[B_H], n * n, "H", 1)) || !(self->f = hold(self, o[B_F], n, "f", 1)) ||
        !(self->lb = hold(self, o[B_LB], n, "lb", 1)) || !(self->ub = hold(self, o[B_UB], n, "ub", 1)) ||
        !(self->C = hold(self, o[B_C], m * n, "C", 1)) || !(self->cu = hold(self, o[B_CU], m, "cu", 1)) ||
        !(self->reg = hold(self, o[B_REG], n * n, "reg", 0)) || !(self->W = hold(self, o[B_W], 36, "W", 0)) ||
        !(self->vlo = hold(self, o[B_VLO], n, "v_lo", 0)) || !(self->vhi = hold(self, o[B_VHI], n, "v_hi", 0)) ||
        !(self->qmin = hold(self, o[B_QMIN], n, "q_min", 0)) || !(self->qmax = hold(self, o[B_QMAX], n, "q_max", 0)))
        return -1;
    if (self->base_rows != 0 && (self->base_rows != 4 || col0 != 0)) {
        PyErr_SetString(PyExc_ValueError, "kernel: base_rows must be 0, or 4 with the base among the variables");
        return -1;
    }
    if (self->base_rows + (self->damper ? self->max_rows : 0) > m) {
        PyErr_SetString(PyExc_ValueError, "kernel: more rows than the row buffer holds");
        return -1;
    }
    return 0;
}

/* A strided float64 view of an argument (released by the caller). */
static int view(PyObject *obj, Py_buffer *b, int ndim, const char *name) {
    if (PyObject_GetBuffer(obj, b, PyBUF_RECORDS_RO) < 0) return -1;
    if (b->itemsize != 8 || b->format == NULL || strcmp(b->format, "d") != 0 || b->ndim != ndim) {
        PyBuffer_Release(b);
        PyErr_Format(PyExc_ValueError, "kernel: %s must be a %d-d float64 array", name, ndim);
        return -1;
    }
    return 0;
}

#define AT1(b, i) (*(const double *)((const char *)(b).buf + (i) * (b).strides[0]))
#define AT2(b, i, j) (*(const double *)((const char *)(b).buf + (i) * (b).strides[0] + (j) * (b).strides[1]))

/* assemble(q, J, v, dt, points, k_prev) -> (k, conflict, d_min, status)
 *   q (nq,), J (6, nv), v (6,), points (p, 2) world or None (no damper rows here), k_prev the rows of last tick.
 *   status 0: done (k rows written, rows k..k_prev cleared); 1: the damper declined (H, f, bounds and the base
 *   rows are written, k = base rows; the caller writes the damper rows and clears); -1: non-finite input, nothing
 *   usable (the caller takes the general code). */
static PyObject *Kernel_assemble(Kernel *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "assemble(q, J, v, dt, points, k_prev)");
        return NULL;
    }
    double dt = PyFloat_AsDouble(args[3]);
    Py_ssize_t k_prev = PyLong_AsSsize_t(args[5]);
    if (PyErr_Occurred()) return NULL;
    Py_buffer qb, Jb, vb, pb;
    if (view(args[0], &qb, 1, "q") < 0) return NULL;
    if (view(args[1], &Jb, 2, "J") < 0) {
        PyBuffer_Release(&qb);
        return NULL;
    }
    if (view(args[2], &vb, 1, "v") < 0) {
        PyBuffer_Release(&qb);
        PyBuffer_Release(&Jb);
        return NULL;
    }
    int have_points = args[4] != Py_None;
    if (have_points && view(args[4], &pb, 2, "points") < 0) {
        PyBuffer_Release(&qb);
        PyBuffer_Release(&Jb);
        PyBuffer_Release(&vb);
        return NULL;
    }
    const Py_ssize_t n = self->n, c0 = self->col0;
    int status = 0, conflict = 0;
    Py_ssize_t k = 0;
    double d_min = INFINITY;
    if (Jb.shape[0] != 6 || Jb.shape[1] < c0 + n || vb.shape[0] != 6 || qb.shape[0] < c0 + n ||
        (have_points && pb.shape[1] != 2)) {
        PyErr_SetString(PyExc_ValueError, "kernel: q, J, v or points of the wrong shape");
        status = -2;
        goto done;
    }
    double A[6 * 64], bneg[6];
    if (n > 64) {
        PyErr_SetString(PyExc_ValueError, "kernel: at most 64 variables");
        status = -2;
        goto done;
    }
    for (Py_ssize_t i = 0; i < qb.shape[0]; i++)
        if (!isfinite(AT1(qb, i))) status = -1;
    for (int i = 0; i < 6 && status == 0; i++) {
        if (!isfinite(AT1(vb, i))) status = -1;
        for (Py_ssize_t j = 0; j < n; j++)
            if (!isfinite(AT2(Jb, i, c0 + j))) status = -1;
    }
    if (status) goto done;
    /* frame task: A = W J, b_neg = -W v */
    const double *W = self->W;
    if (self->diag) {
        for (int i = 0; i < 6; i++) {
            double w = W[7 * i];
            for (Py_ssize_t j = 0; j < n; j++) A[i * n + j] = w * AT2(Jb, i, c0 + j);
            bneg[i] = -w * AT1(vb, i);
        }
    } else {
        for (int i = 0; i < 6; i++) {
            double acc = 0.0;
            for (Py_ssize_t j = 0; j < n; j++) {
                double s = 0.0;
                for (int l = 0; l < 6; l++) s += W[6 * i + l] * AT2(Jb, l, c0 + j);
                A[i * n + j] = s;
            }
            for (int l = 0; l < 6; l++) acc += -W[6 * i + l] * AT1(vb, l);
            bneg[i] = acc;
        }
    }
    /* H = A^T A + reg (symmetric), f = A^T b_neg */
    double *H = self->H, *f = self->f;
    for (Py_ssize_t i = 0; i < n; i++) {
        for (Py_ssize_t j = i; j < n; j++) {
            double s = 0.0;
            for (int r = 0; r < 6; r++) s += A[r * n + i] * A[r * n + j];
            H[i * n + j] = s + self->reg[i * n + j];
            H[j * n + i] = s + self->reg[j * n + i];
        }
        double s = 0.0;
        for (int r = 0; r < 6; r++) s += A[r * n + i] * bneg[r];
        f[i] = s;
    }
    /* velocity then position limits, by precedence */
    const double kq = self->gain / dt;
    for (Py_ssize_t j = 0; j < n; j++) {
        double q = AT1(qb, c0 + j);
        double lower = (self->qmin[j] - q) * kq, upper = (self->qmax[j] - q) * kq;
        double a = lower > self->vlo[j] ? lower : self->vlo[j];
        double b = upper < self->vhi[j] ? upper : self->vhi[j];
        if (a > b) {
            conflict = 1;
            double u = b > self->vlo[j] ? b : self->vlo[j];
            self->ub[j] = u;
            self->lb[j] = a < u ? a : u;
        } else {
            self->lb[j] = a;
            self->ub[j] = b;
        }
    }
    /* base velocity rows in base axes */
    double *C = self->C, *cu = self->cu;
    if (self->base_rows) {
        double yaw = AT1(qb, 2), c = cos(yaw), s = sin(yaw);
        C[0] = c, C[1] = s, C[n] = -c, C[n + 1] = -s;
        C[2 * n] = -s, C[2 * n + 1] = c, C[3 * n] = s, C[3 * n + 1] = -c;
        cu[0] = cu[1] = self->vx_max;
        cu[2] = cu[3] = self->vy_max;
        k = 4;
    }
    /* damper rows, one per point within d_i */
    if (self->damper && have_points) {
        Py_ssize_t np_ = pb.shape[0];
        if (np_ > self->max_rows) {
            status = 1;
            goto done;
        }
        double x0 = AT1(qb, 0), y0 = AT1(qb, 1), yaw = AT1(qb, 2);
        double c = cos(yaw), s = sin(yaw), cx = self->cx, cy = self->cy;
        double tx = -(x0 * c + y0 * s) - cx, ty = x0 * s - y0 * c - cy;
        double scale = self->xi / (self->d_i - self->d_s);
        Py_ssize_t r = k;
        for (Py_ssize_t i = 0; i < np_; i++) {
            double px = AT2(pb, i, 0), py = AT2(pb, i, 1);
            double bx = px * c + py * s + tx, by = py * c - px * s + ty;
            double nx, ny, ex, ey, d;
            if (self->kind == 1) { /* circle */
                double rho = hypot(bx, by);
                if (!(rho > 1e-12)) {
                    if (isnan(rho)) {
                        status = 1;
                        goto done;
                    }
                    rho = 1e-12;
                }
                d = rho - self->radius;
                if (d < d_min) d_min = d;
                if (!(d < self->d_i)) continue;
                nx = -bx / rho;
                ny = -by / rho;
                ex = self->radius * -nx + cx;
                ey = self->radius * -ny + cy;
            } else { /* rectangle, every point outside */
                ex = bx >= -self->hx && bx <= self->hx ? bx : (bx > self->hx ? self->hx : -self->hx);
                ey = by >= -self->hy && by <= self->hy ? by : (by > self->hy ? self->hy : -self->hy);
                nx = ex - bx;
                ny = ey - by;
                d = hypot(nx, ny);
                if (!(d > 1e-9)) {
                    status = 1;
                    goto done;
                }
                if (d < d_min) d_min = d;
                if (!(d < self->d_i)) continue;
                nx /= d;
                ny /= d;
                ex += cx;
                ey += cy;
            }
            double *row = C + r * n;
            row[0] = ny * s - nx * c;
            row[1] = -(nx * s) - ny * c;
            row[2] = nx * ey - ny * ex;
            cu[r] = (d - self->d_s) * scale;
            r++;
        }
        k = r;
    }
    for (Py_ssize_t i = k; i < k_prev && i < self->m; i++) { /* rows beyond the real ones: 0 x <= inf */
        memset(C + i * n, 0, n * sizeof(double));
        cu[i] = INFINITY;
    }
done:
    PyBuffer_Release(&qb);
    PyBuffer_Release(&Jb);
    PyBuffer_Release(&vb);
    if (have_points) PyBuffer_Release(&pb);
    if (status == -2) return NULL;
    if (status == 1) {
        k = self->base_rows;
        d_min = INFINITY;
    }
    return Py_BuildValue("(nidi)", k, conflict, d_min, status);
}

/* finish(x, lam, k, active_tol) -> code
 *   -1: x not finite (x untouched); else x clipped into [lb, ub] in place and code = bound active + 2 row active
 *   (a nonzero multiplier in lam = [bounds; rows], or a slack x - lb, ub - x, cu - C x of the k real rows within
 *   active_tol). */
static PyObject *Kernel_finish(Kernel *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "finish(x, lam, k, active_tol)");
        return NULL;
    }
    Py_ssize_t k = PyLong_AsSsize_t(args[2]);
    double tol = PyFloat_AsDouble(args[3]);
    if (PyErr_Occurred()) return NULL;
    const Py_ssize_t n = self->n;
    if (k < 0 || k > self->m) {
        PyErr_SetString(PyExc_ValueError, "kernel: k outside the row buffer");
        return NULL;
    }
    Py_buffer xb, lb_;
    if (PyObject_GetBuffer(args[0], &xb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) return NULL;
    if (view(args[1], &lb_, 1, "lam") < 0) {
        PyBuffer_Release(&xb);
        return NULL;
    }
    long code = 0;
    if (xb.len != n * 8 || strcmp(xb.format, "d") != 0 || lb_.shape[0] < n + k) {
        PyBuffer_Release(&xb);
        PyBuffer_Release(&lb_);
        PyErr_SetString(PyExc_ValueError, "kernel: x or lam of the wrong size");
        return NULL;
    }
    double *x = (double *)xb.buf;
    for (Py_ssize_t j = 0; j < n; j++)
        if (!isfinite(x[j])) code = -1;
    if (code == 0) {
        int bound = 0, row = 0;
        for (Py_ssize_t j = 0; j < n; j++) {
            double v = x[j];
            v = v > self->lb[j] ? v : self->lb[j];
            v = v < self->ub[j] ? v : self->ub[j];
            x[j] = v;
            if (AT1(lb_, j) != 0.0 || v - self->lb[j] <= tol || self->ub[j] - v <= tol) bound = 1;
        }
        for (Py_ssize_t i = 0; i < k && !row; i++) {
            if (AT1(lb_, n + i) != 0.0) {
                row = 1;
                break;
            }
            double s = 0.0;
            const double *Ci = self->C + i * n;
            for (Py_ssize_t j = 0; j < n; j++) s += Ci[j] * x[j];
            if (self->cu[i] - s <= tol) row = 1;
        }
        code = bound + 2 * row;
    }
    PyBuffer_Release(&xb);
    PyBuffer_Release(&lb_);
    return PyLong_FromLong(code);
}

static PyMethodDef Kernel_methods[] = {
    {"assemble", (PyCFunction)(void (*)(void))Kernel_assemble, METH_FASTCALL,
     "assemble(q, J, v, dt, points, k_prev) -> (k, conflict, d_min, status): level 1 into the held buffers"},
    {"finish", (PyCFunction)(void (*)(void))Kernel_finish, METH_FASTCALL,
     "finish(x, lam, k, active_tol) -> code: clip x, active bound (1) / row (2), -1 non-finite"},
    {NULL, NULL, 0, NULL}};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "wbqp.control.qp._kernel.Kernel",
    .tp_basicsize = sizeof(Kernel),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Level-1 assembly and post-processing of the QP resolver's direct path (see the module source).",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Kernel_init,
    .tp_dealloc = (destructor)Kernel_dealloc,
    .tp_methods = Kernel_methods,
};

static struct PyModuleDef kernel_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_kernel",
    .m_doc = "Compiled direct path of wbqp's QP resolver (optional).",
    .m_size = -1,
};

PyMODINIT_FUNC PyInit__kernel(void) {
    if (PyType_Ready(&KernelType) < 0) return NULL;
    PyObject *m = PyModule_Create(&kernel_module);
    if (m == NULL) return NULL;
    Py_INCREF(&KernelType);
    if (PyModule_AddObject(m, "Kernel", (PyObject *)&KernelType) < 0) {
        Py_DECREF(&KernelType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
