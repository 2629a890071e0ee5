/* The fixed-step closed loop of thesis_ctl.simulate without the NumPy glue.
 *
 * Compiled on first use by thesis_ctl._native (plain CPython C API, no NumPy headers); used by
 * thesis_ctl.simulate._run_fixed when the run is of the common kind (see _native.supported).
 * It steps the *same* scheme as the Python loop, operation for operation:
 *
 *   - the law is the Python callable (sim.calc), called with the same arguments (time as a
 *     Python float, z, a Measurement, the stage's (r, rd, rdd) tuple); or, for computed torque
 *     and Berghuis's law (law_kind 1, 2), its calc written out here operation for operation,
 *     with Pinocchio and numpy.matmul called through Python as the law calls them;
 *   - the plant's forward dynamics is the same pinocchio.aba callable with the same values
 *     (q, v as arrays, u = tau, or tau - b*v for light viscous damping);
 *   - every elementwise operation is the one NumPy performs, in the same order, in IEEE double
 *     (compiled with -ffp-contract=off: no fused multiply-add), so results are bit-identical;
 *     NumPy's elementwise +, -, * are correctly rounded, as is each C operation here.
 *
 * What stays in Python: rare events (a step with no input power, a failed bound check: the
 * loop returns and Python calls the monitor), set-up, the last recorded stage, exceptions.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>
#include <math.h>

typedef struct {
    Py_buffer b;
    int held;
} Buf;

static int get_buf(PyObject *obj, Py_ssize_t len, Buf *out, int writable) {
    out->held = 0;
    int flags = PyBUF_FORMAT | PyBUF_C_CONTIGUOUS | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, &out->b, flags) < 0) return -1;
    out->held = 1;
    if (out->b.format == NULL || strcmp(out->b.format, "d") != 0 ||
        out->b.len != (Py_ssize_t)(len * sizeof(double))) {
        PyErr_Format(PyExc_TypeError, "_loop: expected %zd float64 values", len);
        PyBuffer_Release(&out->b);
        out->held = 0;
        return -1;
    }
    return 0;
}

static void rel(Buf *b) {
    if (b->held) PyBuffer_Release(&b->b);
    b->held = 0;
}

#define D(bb) ((double *)(bb).b.buf)

/* copy `len` float64 values of a returned object into dst (via asarray when it is not a
 * contiguous float64 buffer of that length: the law's contract is a float array) */
static int copy_values(PyObject *obj, Py_ssize_t len, double *dst, PyObject *asarray) {
    Buf b;
    if (get_buf(obj, len, &b, 0) == 0) {
        if (len) memcpy(dst, b.b.buf, (size_t)len * sizeof(double));
        rel(&b);
        return 0;
    }
    PyErr_Clear();
    PyObject *arr = PyObject_CallOneArg(asarray, obj);
    if (arr == NULL) return -1;
    int rc = get_buf(arr, len, &b, 0);
    if (rc == 0) {
        if (len) memcpy(dst, b.b.buf, (size_t)len * sizeof(double));
        rel(&b);
    }
    Py_DECREF(arr);
    return rc;
}

typedef struct {
    PyObject *calc, *aba, *model, *data, *asarray;
    PyObject *zs, *meas, *qs, *vs; /* tuples of 4 */
    PyObject *U;                   /* u = tau - b*v buffer (damped plant) */
    Py_ssize_t n, nz, nx, every, m;
    int euler, damped, noise, rec_vm;
    double dt, Ts;
    double *X, *S, *X0, *b, *bound, *U_d, *VM, *noise_d, *HT, *ZH;
    Py_ssize_t noise_rows;
    double *rt, *rx, *ra, *rr, *rrd, *rrdd, *rtau, *rvm;
    long long *rec_k;
    /* computed torque evaluated here (law_kind 1): tau = rnea(q, v, rdd - Kd(v - rd) - Kp(q - r))
     * [+ B rd + Fc sgn(rd)], the same operations as ComputedTorque.calc (+ FrictionFeedforward) */
    int law_kind, ff;
    PyObject *rnea, *cmodel, *cdata, *A, *mvs;
    double *kp, *kd, *ffb, *ffc, *A_d;
    /* Berghuis (law_kind 2), the operations of Berghuis.calc with the Slotine–Li kernel of
     * thesis_ctl.inertia and a base (column subset) or full parameterization; the matrix
     * products and e·e through numpy.matmul (the same BLAS calls as the Python law) */
    PyObject *matmul, *W, *WT, *E, *Sv, *RA1, *RA2, *RA3, *RZ;
    double *kg, *W_d, *E_d, *Sv_d, *RA1_d, *RA2_d, *RA3_d, *known;
    long long *idx;
    int w_fortran; /* W's layout: that of the Python law's W (numpy's fancy index gives F) */
    double lam0, inv_sqrt8;
    Py_ssize_t p;
} Ctx;

static double np_sign(double x) {
    /* numpy.sign: 1, -1, 0 for ±0, NaN for NaN */
    return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : (x == 0.0 ? 0.0 : x));
}

/* tau += B̂ rd + F̂c sgn(rd) when the law has its friction feedforward, in the operation order of
 * FrictionFeedforward.__call__ */
static void add_feedforward(const Ctx *c, const double *rd, double *tau) {
    if (!c->ff) return;
    for (Py_ssize_t i = 0; i < c->n; i++)
        tau[i] = (tau[i] + c->ffb[i] * rd[i]) + c->ffc[i] * np_sign(rd[i]);
}

/* rv: the stage's (r, rd, rdd), 3 n values of the reference grid */
static int law_ct(Ctx *c, int j, const double *rv, double *tau) {
    Py_ssize_t n = c->n;
    double *xs = c->S + j * c->nx;
    double *q = xs, *v = c->noise ? c->VM + j * n : xs + n;
    const double *r = rv, *rd = rv + n, *rdd = rv + 2 * n;
    for (Py_ssize_t i = 0; i < n; i++)
        c->A_d[i] = (rdd[i] - c->kd[i] * (v[i] - rd[i])) - c->kp[i] * (q[i] - r[i]);
    PyObject *res = PyObject_CallFunctionObjArgs(c->rnea, c->cmodel, c->cdata,
                                                 PyTuple_GET_ITEM(c->qs, j),
                                                 PyTuple_GET_ITEM(c->mvs, j), c->A, NULL);
    if (res == NULL) return -1;
    int rc = copy_values(res, n, tau, c->asarray);
    Py_DECREF(res);
    if (rc < 0) return -1;
    add_feedforward(c, rd, tau);
    return 0;
}

/* Berghuis.calc at stage j (3.3–3.4): e = q − r, λ = λ0 / (1 + ‖e‖), W = Y(q, q̇ − λe, ṙ, r̈),
 * τ = W θ̂ + τ_known − K1 e − K2 ė, ż = −k_g Wᵀ(ė + λe) [+ the friction feedforward]. */
static int law_berghuis(Ctx *c, int j, const double *rv, double *tau, double *zdot) {
    Py_ssize_t n = c->n, p = c->p, nb = 10 * n;
    double *xs = c->S + j * c->nx;
    double *q = xs, *v = c->noise ? c->VM + j * n : xs + n;
    const double *r = rv, *rd = rv + n, *rdd = rv + 2 * n;
    double *e = c->E_d, *S = c->Sv_d;
    for (Py_ssize_t i = 0; i < n; i++) e[i] = q[i] - r[i];
    /* norm(e) = math.sqrt(float(e @ e)) */
    PyObject *ee = PyObject_CallFunctionObjArgs(c->matmul, c->E, c->E, NULL);
    if (ee == NULL) return -1;
    double e2 = PyFloat_AsDouble(ee);
    Py_DECREF(ee);
    if (e2 == -1.0 && PyErr_Occurred()) return -1;
    if (e2 < 0.0) {
        PyErr_SetString(PyExc_ValueError, "math domain error");
        return -1;
    }
    double lam = c->lam0 / (1.0 + sqrt(e2));
    /* w = v − λe; the kernel's arguments (w + ṙ)/√8·, r̈/2, (w − ṙ)/2 */
    for (Py_ssize_t i = 0; i < n; i++) {
        double w = v[i] - lam * e[i];
        c->RA1_d[i] = (w + rd[i]) * c->inv_sqrt8;
        c->RA2_d[i] = 0.5 * rdd[i];
        c->RA3_d[i] = 0.5 * (w - rd[i]);
    }
    PyObject *qo = PyTuple_GET_ITEM(c->qs, j);
    PyObject *Y1 =
        PyObject_CallFunctionObjArgs(c->rnea, c->cmodel, c->cdata, qo, c->RA1, c->RA2, NULL);
    if (Y1 == NULL) return -1;
    PyObject *Y2 =
        PyObject_CallFunctionObjArgs(c->rnea, c->cmodel, c->cdata, qo, c->RA3, c->RZ, NULL);
    if (Y2 == NULL) {
        Py_DECREF(Y1);
        return -1;
    }
    Buf b1, b2;
    int rc = -1;
    if (get_buf(Y1, n * nb, &b1, 0) == 0) {
        if (get_buf(Y2, n * nb, &b2, 0) == 0) {
            const double *y1 = D(b1), *y2 = D(b2);
            /* W = Y[:, idx] (or Y) with Y = [2 Y1 − Y2, diag(r̈)] */
            for (Py_ssize_t i = 0; i < n; i++) {
                for (Py_ssize_t k = 0; k < p; k++) {
                    Py_ssize_t col = c->idx ? (Py_ssize_t)c->idx[k] : k;
                    double y;
                    if (col < nb)
                        y = 2.0 * y1[i * nb + col] - y2[i * nb + col];
                    else
                        y = (col - nb == i) ? rdd[i] : 0.0;
                    c->W_d[c->w_fortran ? k * n + i : i * p + k] = y;
                }
            }
            rc = 0;
            rel(&b2);
        }
        rel(&b1);
    }
    Py_DECREF(Y1);
    Py_DECREF(Y2);
    if (rc < 0) return -1;
    /* τ = W θ̂ + τ_known − K1 e − K2 ė */
    PyObject *Wz = PyObject_CallFunctionObjArgs(c->matmul, c->W, PyTuple_GET_ITEM(c->zs, j), NULL);
    if (Wz == NULL) return -1;
    rc = copy_values(Wz, n, tau, c->asarray);
    Py_DECREF(Wz);
    if (rc < 0) return -1;
    for (Py_ssize_t i = 0; i < n; i++) {
        double ed = v[i] - rd[i];
        tau[i] = ((tau[i] + c->known[i]) - c->kp[i] * e[i]) - c->kd[i] * ed;
        S[i] = ed + lam * e[i];
    }
    /* ż = −k_g (Wᵀ (ė + λe)) */
    PyObject *WS = PyObject_CallFunctionObjArgs(c->matmul, c->WT, c->Sv, NULL);
    if (WS == NULL) return -1;
    rc = copy_values(WS, p, zdot, c->asarray);
    Py_DECREF(WS);
    if (rc < 0) return -1;
    for (Py_ssize_t k = 0; k < p; k++) zdot[k] = (-c->kg[k]) * zdot[k];
    add_feedforward(c, rd, tau);
    return 0;
}

/* The law at stage j (state in S[j], its measurement meas[j]); writes tau and zdot.
 * Returns 0, or -1 with an exception set. */
static int law(Ctx *c, int j, double t, Py_ssize_t k, PyObject *ref, const double *rv,
               double *tau, double *zdot) {
    Py_ssize_t n = c->n;
    double *xs = c->S + j * c->nx;
    if (c->noise) {
        Py_ssize_t kk = k < c->noise_rows - 1 ? k : c->noise_rows - 1;
        double *w = c->noise_d + kk * n, *vm = c->VM + j * n, *v = xs + n;
        for (Py_ssize_t i = 0; i < n; i++) vm[i] = v[i] + w[i];
    }
    if (c->law_kind == 1) return law_ct(c, j, rv, tau);
    if (c->law_kind == 2) return law_berghuis(c, j, rv, tau, zdot);
    PyObject *tobj = PyFloat_FromDouble(t);
    if (tobj == NULL) return -1;
    PyObject *res = PyObject_CallFunctionObjArgs(c->calc, tobj, PyTuple_GET_ITEM(c->zs, j),
                                                 PyTuple_GET_ITEM(c->meas, j), ref, NULL);
    Py_DECREF(tobj);
    if (res == NULL) return -1;
    PyObject *tau_o = NULL, *zdot_o = NULL;
    if (PyTuple_Check(res) && PyTuple_GET_SIZE(res) == 2) {
        tau_o = PyTuple_GET_ITEM(res, 0);
        zdot_o = PyTuple_GET_ITEM(res, 1);
    } else {
        PyErr_SetString(PyExc_TypeError, "a law's calc must return (tau, zdot)");
        Py_DECREF(res);
        return -1;
    }
    if (copy_values(tau_o, n, tau, c->asarray) < 0 ||
        copy_values(zdot_o, c->nz, zdot, c->asarray) < 0) {
        Py_DECREF(res);
        return -1;
    }
    Py_DECREF(res);
    return 0;
}

/* q̈ = aba(model, data, q_j, v_j, u) with u = tau (or tau - b*v), into a. */
static int plant(Ctx *c, int j, const double *tau, double *a) {
    Py_ssize_t n = c->n;
    double *xs = c->S + j * c->nx;
    if (c->damped) {
        double *v = xs + n;
        for (Py_ssize_t i = 0; i < n; i++) c->U_d[i] = tau[i] - c->b[i] * v[i];
    } else {
        /* the input array holds a copy of tau (the law's own array is not kept) */
        memcpy(c->U_d, tau, (size_t)n * sizeof(double));
    }
    PyObject *res = PyObject_CallFunctionObjArgs(c->aba, c->model, c->data,
                                                 PyTuple_GET_ITEM(c->qs, j),
                                                 PyTuple_GET_ITEM(c->vs, j), c->U, NULL);
    if (res == NULL) return -1;
    int rc = copy_values(res, n, a, c->asarray);
    Py_DECREF(res);
    return rc;
}

static int all_zero(const double *u, Py_ssize_t n) {
    for (Py_ssize_t i = 0; i < n; i++)
        if (u[i] != 0.0) return 0;
    return 1;
}

/* run(ctx, k_start, k_stop, rows, k_rows0, grid) -> (k_next, code)
 *   grid: the reference chunk, float64 (3, m, 3, n): [stage time t_k, t_k + dt/2, t_k + dt]
 *   × [steps k_rows0 … k_rows0 + m − 1] × [r, rd, rdd]; rows: the same as a list of m tuples
 *   of 3 (r, rd, rdd) tuples of arrays (what a Python law receives), or None for a law
 *   evaluated here.
 *   code 0: steps k_start..k_stop-1 done;
 *   code 1: step k_next-1 done but its verification needs Python (passive step);
 *   code 2: step k_next-1 done, its fused bound check failed (Python diagnoses). */
static PyObject *run(PyObject *self, PyObject *args) {
    PyObject *ctx, *rows, *grid_o;
    Py_ssize_t k_start, k_stop, k_rows0;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!nnOnO", &PyTuple_Type, &ctx, &k_start, &k_stop, &rows,
                          &k_rows0, &grid_o))
        return NULL;
    if (PyTuple_GET_SIZE(ctx) != 56) {
        PyErr_SetString(PyExc_ValueError, "_loop.run: bad context");
        return NULL;
    }
    Ctx c;
    memset(&c, 0, sizeof c);
    Buf bufs[48]; /* at most 37 are taken below */
    int nb = 0;
    PyObject *ret = NULL;
#define ITEM(i) PyTuple_GET_ITEM(ctx, i)
    c.calc = ITEM(0);
    c.aba = ITEM(1);
    c.model = ITEM(2);
    c.data = ITEM(3);
    c.asarray = ITEM(4);
    c.zs = ITEM(5);
    c.meas = ITEM(6);
    c.qs = ITEM(7);
    c.vs = ITEM(8);
    c.U = ITEM(9);
    c.n = PyLong_AsSsize_t(ITEM(10));
    c.nz = PyLong_AsSsize_t(ITEM(11));
    c.every = PyLong_AsSsize_t(ITEM(12));
    c.m = PyLong_AsSsize_t(ITEM(13));
    c.euler = PyObject_IsTrue(ITEM(14));
    c.dt = PyFloat_AsDouble(ITEM(15));
    c.Ts = PyFloat_AsDouble(ITEM(16));
    if (PyErr_Occurred()) return NULL;
    c.nx = 2 * c.n + c.nz;
    Py_ssize_t n = c.n, nz = c.nz, nx = c.nx, n2 = 2 * n;
    /* buffers: 17 X, 18 S (4*nx), 19 X0, 20 b or None, 21 bound, 22 VM (4*n) or None,
     * 23 noise or None, 24 HT (n), 25 ZH (nz), 26 record arrays tuple, 27 rec_k int64[1],
     * 28 noise rows, 29 U (n) */
#define GETW(idx, len, dst, w)                                        \
    do {                                                              \
        if (get_buf(ITEM(idx), (len), &bufs[nb], (w)) < 0) goto done; \
        dst = D(bufs[nb]);                                            \
        nb++;                                                         \
    } while (0)
#define GET(idx, len, dst) GETW(idx, len, dst, 1)
    GET(17, nx, c.X);
    GET(18, 4 * nx, c.S);
    GET(19, nx, c.X0);
    c.damped = ITEM(20) != Py_None;
    if (c.damped) GETW(20, n, c.b, 0);
    GETW(21, nx, c.bound, 0);
    c.noise = ITEM(23) != Py_None;
    c.noise_rows = PyLong_AsSsize_t(ITEM(28));
    if (PyErr_Occurred()) goto done;
    if (c.noise) {
        GET(22, 4 * n, c.VM);
        GETW(23, c.noise_rows * n, c.noise_d, 0);
    }
    GET(24, n, c.HT);
    if (nz) GET(25, nz, c.ZH);
    GET(29, n, c.U_d);
    double *grid;
    Py_ssize_t mc;
    {
        Py_buffer gb;
        if (PyObject_GetBuffer(grid_o, &gb, PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) < 0) goto done;
        bufs[nb].b = gb;
        bufs[nb].held = 1;
        nb++;
        if (gb.format == NULL || strcmp(gb.format, "d") != 0 || n == 0 ||
            gb.len % (Py_ssize_t)(9 * n * sizeof(double)) != 0) {
            PyErr_SetString(PyExc_TypeError, "_loop.run: the reference grid must be (3, m, 3, n)");
            goto done;
        }
        grid = (double *)gb.buf;
        mc = gb.len / (Py_ssize_t)(9 * n * sizeof(double));
    }
    if (k_start < k_rows0 || k_stop > k_rows0 + mc ||
        (rows != Py_None && (!PyList_Check(rows) || PyList_GET_SIZE(rows) != mc))) {
        PyErr_SetString(PyExc_ValueError, "_loop.run: steps outside the reference chunk");
        goto done;
    }
    /* 30 law kind, 31 rnea, 32 model, 33 data of the law, 34 Kp, 35 Kd, 36 B̂ or None,
     * 37 F̂c, 38 a_des buffer, 39 the stages' measured-velocity arrays */
    c.law_kind = (int)PyLong_AsLong(ITEM(30));
    if (PyErr_Occurred()) goto done;
    if (c.law_kind == 1 || c.law_kind == 2) {
        /* shared by both inline laws: the Pinocchio function, the law's model and data, the
         * gains K_p/K1 and K_d/K2, the feedforward, the measured velocities */
        c.rnea = ITEM(31);
        c.cmodel = ITEM(32);
        c.cdata = ITEM(33);
        c.mvs = ITEM(39);
        GETW(34, n, c.kp, 0);
        GETW(35, n, c.kd, 0);
        c.ff = ITEM(36) != Py_None;
        if (c.ff) {
            GETW(36, n, c.ffb, 0);
            GETW(37, n, c.ffc, 0);
        }
    }
    if (c.law_kind == 1) {
        c.A = ITEM(38);
        GET(38, n, c.A_d);
    } else if (c.law_kind == 2) {
        /* 31 computeJointTorqueRegressor, 32 model, 33 data, 34 K1, 35 K2, 36 B̂ or None,
         * 37 F̂c, 39 measured velocities, 40 k_g, 41 λ0, 42 column indices (int64) or None,
         * 43 W (n × p), 44 Wᵀ (its view), 45 numpy.matmul, 46 e, 47 S, 48–50 the kernel's
         * argument buffers, 51 zeros, 52 τ_known, 53 1/√8, 54 p, 55 W in Fortran order */
        c.p = PyLong_AsSsize_t(ITEM(54));
        c.lam0 = PyFloat_AsDouble(ITEM(41));
        c.inv_sqrt8 = PyFloat_AsDouble(ITEM(53));
        if (PyErr_Occurred()) goto done;
        if (c.p != nz) {
            PyErr_SetString(PyExc_ValueError, "_loop.run: Berghuis's state is θ̂ (p = nz)");
            goto done;
        }
        GETW(40, c.p, c.kg, 0);
        if (ITEM(42) != Py_None) {
            Py_buffer ib;
            if (PyObject_GetBuffer(ITEM(42), &ib, PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) < 0)
                goto done;
            bufs[nb].b = ib;
            bufs[nb].held = 1;
            nb++;
            if (ib.len != (Py_ssize_t)(c.p * 8) || ib.itemsize != 8 || ib.format == NULL ||
                (strcmp(ib.format, "q") != 0 && strcmp(ib.format, "l") != 0)) {
                PyErr_SetString(PyExc_TypeError, "_loop.run: column indices must be int64[p]");
                goto done;
            }
            c.idx = (long long *)ib.buf;
            for (Py_ssize_t k = 0; k < c.p; k++)
                if (c.idx[k] < 0 || c.idx[k] >= 11 * n) {
                    PyErr_SetString(PyExc_ValueError, "_loop.run: column index out of range");
                    goto done;
                }
        } else if (c.p != 11 * n) {
            PyErr_SetString(PyExc_ValueError, "_loop.run: a full parameterization has 11 n");
            goto done;
        }
        c.W = ITEM(43);
        c.WT = ITEM(44);
        c.matmul = ITEM(45);
        c.E = ITEM(46);
        c.Sv = ITEM(47);
        c.RA1 = ITEM(48);
        c.RA2 = ITEM(49);
        c.RA3 = ITEM(50);
        c.RZ = ITEM(51);
        c.w_fortran = PyObject_IsTrue(ITEM(55));
        if (c.w_fortran < 0) goto done;
        /* the buffer written: W itself (C order) or its transpose, C-contiguous (F order) */
        GET(c.w_fortran ? 44 : 43, n * c.p, c.W_d);
        GET(46, n, c.E_d);
        GET(47, n, c.Sv_d);
        GET(48, n, c.RA1_d);
        GET(49, n, c.RA2_d);
        GET(50, n, c.RA3_d);
        GETW(52, n, c.known, 0);
    }
    {
        PyObject *rec = ITEM(26);
        if (!PyTuple_Check(rec) || PyTuple_GET_SIZE(rec) != 9) {
            PyErr_SetString(PyExc_ValueError, "_loop.run: bad record tuple");
            goto done;
        }
        Py_ssize_t n_rec = PyLong_AsSsize_t(PyTuple_GET_ITEM(rec, 8));
        if (PyErr_Occurred()) goto done;
#define GETR(idx, len, dst)                                                      \
    do {                                                                         \
        if (get_buf(PyTuple_GET_ITEM(rec, idx), (len), &bufs[nb], 1) < 0) goto done; \
        dst = D(bufs[nb]);                                                       \
        nb++;                                                                    \
    } while (0)
        GETR(0, n_rec, c.rt);
        GETR(1, n_rec * nx, c.rx);
        GETR(2, n_rec * n, c.ra);
        GETR(3, n_rec * n, c.rr);
        GETR(4, n_rec * n, c.rrd);
        GETR(5, n_rec * n, c.rrdd);
        GETR(6, n_rec * n, c.rtau);
        c.rec_vm = PyTuple_GET_ITEM(rec, 7) != Py_None;
        if (c.rec_vm) GETR(7, n_rec * n, c.rvm);
        {
            Py_buffer kb;
            if (PyObject_GetBuffer(ITEM(27), &kb, PyBUF_WRITABLE | PyBUF_FORMAT) < 0) goto done;
            if (kb.len != 8 || kb.format == NULL ||
                (strcmp(kb.format, "q") != 0 && strcmp(kb.format, "l") != 0)) {
                PyBuffer_Release(&kb);
                PyErr_SetString(PyExc_TypeError, "_loop.run: rec_k must be int64[1]");
                goto done;
            }
            c.rec_k = (long long *)kb.buf;
            bufs[nb].b = kb;
            bufs[nb].held = 1;
            nb++;
        }
        if (c.rec_k[0] < 0) {
            PyErr_SetString(PyExc_ValueError, "_loop.run: bad record index");
            goto done;
        }
        (void)n_rec;
    }

    {
        double *K = PyMem_Malloc((size_t)(4 * nx + 4 * n + 1) * sizeof(double));
        if (K == NULL) {
            PyErr_NoMemory();
            goto done;
        }
        double *tau = K + 4 * nx; /* the law's torque at the 4 stages, 4 × n */
        double h2 = 0.5 * c.dt, dt6 = c.dt / 6.0, dt = c.dt;
        Py_ssize_t k = k_start;
        int code = 0;
        for (; k < k_stop; k++) {
            double t = (double)k * dt;
            Py_ssize_t jr = k - k_rows0;
            PyObject *ref1 = NULL, *ref2 = NULL, *ref4 = NULL;
            if (rows != Py_None) {
                PyObject *row = PyList_GET_ITEM(rows, jr);
                if (!PyTuple_Check(row) || PyTuple_GET_SIZE(row) != 3) {
                    PyErr_SetString(PyExc_TypeError, "_loop.run: bad reference row");
                    PyMem_Free(K);
                    goto done;
                }
                ref1 = PyTuple_GET_ITEM(row, 0);
                ref2 = PyTuple_GET_ITEM(row, 1);
                ref4 = PyTuple_GET_ITEM(row, 2);
            } else if (c.law_kind == 0) {
                PyErr_SetString(PyExc_ValueError, "_loop.run: a Python law needs the rows");
                PyMem_Free(K);
                goto done;
            }
            const double *rv1 = grid + (0 * mc + jr) * 3 * n, *rv2 = grid + (1 * mc + jr) * 3 * n,
                         *rv4 = grid + (2 * mc + jr) * 3 * n;
            double *X = c.X;
            int sampled = c.m > 0;
            if (sampled && k % c.m == 0) {
                if (k) {
                    for (Py_ssize_t i = 0; i < nz; i++) X[n2 + i] = X[n2 + i] + c.Ts * c.ZH[i];
                }
                memcpy(c.S, X, (size_t)nx * sizeof(double));
                if (law(&c, 0, t, k, ref1, rv1, c.HT, c.ZH) < 0) {
                    PyMem_Free(K);
                    goto done;
                }
            }
            /* stage 1 at (t, X) */
            memcpy(c.S, X, (size_t)nx * sizeof(double));
            double *k1 = K;
            if (sampled) {
                memcpy(tau, c.HT, (size_t)n * sizeof(double));
                for (Py_ssize_t i = 0; i < nz; i++) k1[n2 + i] = 0.0;
            } else if (law(&c, 0, t, k, ref1, rv1, tau, k1 + n2) < 0) {
                PyMem_Free(K);
                goto done;
            }
            memcpy(k1, X + n, (size_t)n * sizeof(double));
            if (plant(&c, 0, tau, k1 + n) < 0) {
                PyMem_Free(K);
                goto done;
            }
            if (k % c.every == 0) {
                long long ri = c.rec_k[0];
                c.rt[ri] = t;
                memcpy(c.rx + ri * nx, X, (size_t)nx * sizeof(double));
                memcpy(c.ra + ri * n, k1 + n, (size_t)n * sizeof(double));
                memcpy(c.rr + ri * n, rv1, (size_t)n * sizeof(double));
                memcpy(c.rrd + ri * n, rv1 + n, (size_t)n * sizeof(double));
                memcpy(c.rrdd + ri * n, rv1 + 2 * n, (size_t)n * sizeof(double));
                memcpy(c.rtau + ri * n, tau, (size_t)n * sizeof(double));
                if (c.rec_vm) memcpy(c.rvm + ri * n, c.VM, (size_t)n * sizeof(double));
                c.rec_k[0] = ri + 1;
            }
            int passive;
            memcpy(c.X0, X, (size_t)nx * sizeof(double));
            if (c.euler) {
                passive = all_zero(tau, n);
                for (Py_ssize_t i = 0; i < nx; i++) X[i] = X[i] + dt * k1[i];
            } else {
                double ts[4] = {t, t + h2, t + h2, t + dt};
                double cs[4] = {0.0, h2, h2, dt};
                PyObject *refs[4] = {ref1, ref2, ref2, ref4};
                const double *rvs[4] = {rv1, rv2, rv2, rv4};
                for (int j = 1; j < 4; j++) {
                    double *kp = K + (j - 1) * nx, *kj = K + j * nx, *xs = c.S + j * nx;
                    double cj = cs[j];
                    for (Py_ssize_t i = 0; i < nx; i++) xs[i] = X[i] + cj * kp[i];
                    double *tj = tau + j * n;
                    if (sampled) {
                        memcpy(tj, c.HT, (size_t)n * sizeof(double));
                        for (Py_ssize_t i = 0; i < nz; i++) kj[n2 + i] = 0.0;
                    } else if (law(&c, j, ts[j], k, refs[j], rvs[j], tj, kj + n2) < 0) {
                        PyMem_Free(K);
                        goto done;
                    }
                    memcpy(kj, xs + n, (size_t)n * sizeof(double));
                    if (plant(&c, j, tj, kj + n) < 0) {
                        PyMem_Free(K);
                        goto done;
                    }
                }
                passive = all_zero(tau, n) && all_zero(tau + n, n) && all_zero(tau + 2 * n, n) &&
                          all_zero(tau + 3 * n, n);
                double *k2 = K + nx, *k3 = K + 2 * nx, *k4 = K + 3 * nx;
                for (Py_ssize_t i = 0; i < nx; i++)
                    X[i] = X[i] + dt6 * (((k1[i] + 2.0 * k2[i]) + 2.0 * k3[i]) + k4[i]);
            }
            int ok = 1;
            for (Py_ssize_t i = 0; i < nx; i++) {
                if (!(fabs(X[i]) <= c.bound[i])) {
                    ok = 0;
                    break;
                }
            }
            if (passive || !ok) {
                code = passive ? 1 : 2;
                k++;
                break;
            }
        }
        PyMem_Free(K);
        ret = Py_BuildValue("ni", k, code);
    }
done:
    for (int i = 0; i < nb; i++) rel(&bufs[i]);
    return ret;
#undef ITEM
#undef GET
#undef GETW
#undef GETR
}

static PyMethodDef methods[] = {
    {"run", run, METH_VARARGS, "Step the fixed-step closed loop (see thesis_ctl._native)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef moddef = {PyModuleDef_HEAD_INIT, "_thesis_ctl_loop", NULL, -1, methods,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__thesis_ctl_loop(void) { return PyModule_Create(&moddef); }
