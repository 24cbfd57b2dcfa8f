/* pingrasp.kernel_c, construction (issue 11): the contacts' given arrays, their frames and adjoints, the contact
 * Jacobians and the joints' Hessians, the numbers the construction checks test, and K_θ's positive-definiteness
 * certificate, each in one call: what pingrasp.grasp_lean, pingrasp.kinematics.Kinematics.local_jacobians_factored,
 * pingrasp.grasp_checks.check_grasp_physics and pingrasp.validation.certified_cholesky compute with numpy, which
 * stays the reference (tests/test_kernel.py).
 */
#include "kernel_c_linalg.h"
/* ---- contact frames and contact Jacobians (pingrasp.grasp_lean.resolve_common, Kinematics.local_jacobians) ---- */

/* Contact axes [l, m, n] (columns of R, 3×3 row-major) of a normal, as pingrasp.grasp_lean.contact_axes_list makes
 * them (the same operations in the same order): n normalised, l the world axis least aligned with n projected on
 * the tangent plane, m = n × l. Returns 0, or 1 for a normal that is zero, not finite or beyond ±bound. */
static int contact_axes(const double *nrm, double bound, double *R) {
    const double x = nrm[0], y = nrm[1], z = nrm[2];
    if (!(fabs(x) <= bound && fabs(y) <= bound && fabs(z) <= bound)) return 1;
    const double s = sqrt(x * x + y * y + z * z);
    if (!(s > 1e-12)) return 1;
    const double n0 = x / s, n1 = y / s, n2 = z / s, a0 = fabs(n0), a1 = fabs(n1), a2 = fabs(n2);
    double t0, t1, t2;
    if (a0 <= a1 && a0 <= a2) t0 = 1.0 - n0 * n0, t1 = 0.0 - n0 * n1, t2 = 0.0 - n0 * n2;
    else if (a1 <= a2) t0 = 0.0 - n1 * n0, t1 = 1.0 - n1 * n1, t2 = 0.0 - n1 * n2;
    else t0 = 0.0 - n2 * n0, t1 = 0.0 - n2 * n1, t2 = 1.0 - n2 * n2;
    const double tn = sqrt(t0 * t0 + t1 * t1 + t2 * t2), l0 = t0 / tn, l1 = t1 / tn, l2 = t2 / tn;
    const double r[9] = {l0, n1 * l2 - n2 * l1, n0, l1, n2 * l0 - n0 * l2, n1, l2, n0 * l1 - n1 * l0, n2};
    memcpy(R, r, sizeof r);
    return 0;
}

/* Ad = [[R, p̂ R], [0, R]] (6×6) with R = R_OPᵀ Rq and p = R_OPᵀ (o − x): the twist map of a frame (rotation Rq,
 * origin o) into the contact frame P (axes R_OP, origin x) (pingrasp.grasp_contacts.adjoint, eq. 1.4). */
static void contact_adjoint(const double *R_OP, const double *Rq, int rq_stride, const double *o, const double *x,
                            double *Ad) {
    double R[9], p[3], d[3] = {o[0] - x[0], o[1] - x[1], o[2] - x[2]};
    for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++)
            R[a * 3 + b] = R_OP[0 * 3 + a] * Rq[0 * rq_stride + b] + R_OP[1 * 3 + a] * Rq[1 * rq_stride + b] +
                           R_OP[2 * 3 + a] * Rq[2 * rq_stride + b];
        p[a] = R_OP[0 * 3 + a] * d[0] + R_OP[1 * 3 + a] * d[1] + R_OP[2 * 3 + a] * d[2];
    }
    memset(Ad, 0, sizeof(double) * 36);
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            Ad[a * 6 + b] = Ad[(a + 3) * 6 + b + 3] = R[a * 3 + b];
        }
    for (int b = 0; b < 3; b++) {   /* p̂ R, p̂ = [[0, −p2, p1], [p2, 0, −p0], [−p1, p0, 0]] */
        Ad[0 * 6 + 3 + b] = -p[2] * R[3 + b] + p[1] * R[6 + b];
        Ad[1 * 6 + 3 + b] = p[2] * R[b] - p[0] * R[6 + b];
        Ad[2 * 6 + 3 + b] = -p[1] * R[b] + p[0] * R[3 + b];
    }
}

/* contact_frames(T_j, T_f, normals, given, R_B, p_B, bound, out) -> status (0, or 1: a normal to refuse)
 *
 * T_j (n,4,4) the contacts' joint placements; T_f (n,4,4) their frames' (T_j · placement, by the caller's numpy:
 * the default normal is the frame's +z axis, whose least-aligned world axis must tie-break as on the numpy path,
 * bit for bit); normals (n,3) and
 * given (n,) int64 (0: the frame's +z axis); R_B (3,3), p_B (3,) the object pose. out (n·9 + n·3 + 72n): R_OP
 * (n,3,3), the contact points (n,3), then Ad(X_PB) = ^P_BJ_i (n,6,6) and Ad(X_Fj) (n,6,6). */
PyObject *pg_contact_frames(PyObject *Py_UNUSED(self), PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "pingrasp.kernel_c.contact_frames takes 8 arguments");
        return NULL;
    }
    Py_buffer gp;
    if (PyObject_GetBuffer(args[3], &gp, PyBUF_SIMPLE) != 0) return NULL;
    const Py_ssize_t n = gp.len / 8;
    PyBuffer_Release(&gp);
    const double bound = PyFloat_AsDouble(args[6]);
    if (PyErr_Occurred()) return NULL;
    if (n < 1 || n > 4096) {
        PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.contact_frames: 1 to 4096 contacts");
        return NULL;
    }
    Buf b[7];
    memset(b, 0, sizeof b);
    if (pg_get_buffer(args[0], &b[0], n * 16, 0, 0, "T_j") || pg_get_buffer(args[1], &b[1], n * 16, 0, 0, "T_f") ||
        pg_get_buffer(args[2], &b[2], n * 3, 0, 0, "normals") || pg_get_buffer(args[3], &b[3], n, 1, 0, "given") ||
        pg_get_buffer(args[4], &b[4], 9, 0, 0, "R_B") || pg_get_buffer(args[5], &b[5], 3, 0, 0, "p_B") ||
        pg_get_buffer(args[7], &b[6], n * 84, 0, 1, "out")) {
        pg_release(b, 7);
        return NULL;
    }
    const double *Tj = b[0].view.buf, *Tf = b[1].view.buf, *N = b[2].view.buf, *R_B = b[4].view.buf,
                 *p_B = b[5].view.buf;
    const int64_t *given = b[3].view.buf;
    double *R_OP = b[6].view.buf, *X = R_OP + 9 * n, *AdB = X + 3 * n, *AdF = AdB + 36 * n;
    int status = 0;
    for (Py_ssize_t i = 0; i < n && !status; i++) {
        const double *T = Tj + 16 * i, *F = Tf + 16 * i;
        const double z[3] = {F[2], F[6], F[10]}, x[3] = {F[3], F[7], F[11]}, o[3] = {T[3], T[7], T[11]};
        if (contact_axes(given[i] ? N + 3 * i : z, bound, R_OP + 9 * i)) status = 1;
        memcpy(X + 3 * i, x, sizeof x);
        if (!status) {
            contact_adjoint(R_OP + 9 * i, R_B, 3, p_B, x, AdB + 36 * i);
            contact_adjoint(R_OP + 9 * i, T, 4, o, x, AdF + 36 * i);
        }
    }
    pg_release(b, 7);
    return PyLong_FromLong(status);
}

/* joint_jacobians(Jj, hessians, AdF, tv, column_major, J_out, raw_out) -> None
 *
 * Jj: a list of n (6, nv) joint Jacobians; hessians: a list of n (6, nv, nv) kinematic Hessians as the binding
 * returns them (or None); AdF (n,6,6) the frames' joint adjoints; tv (m,) int64 tangent columns. J_out (n,6,m):
 * J_i = AdF_i Jj_i[:, tv]; raw_out (nv², n, 6): the Hessians in pingrasp.kinematics.JointHessians' layout (row p of
 * H.reshape(nv², 6) if column_major, else of H.reshape(6, nv²)ᵀ). */
PyObject *pg_joint_jacobians(PyObject *Py_UNUSED(self), PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 7 || !PyList_Check(args[0]) || (args[1] != Py_None && !PyList_Check(args[1]))) {
        PyErr_SetString(PyExc_TypeError, "pingrasp.kernel_c.joint_jacobians takes (list, list or None, 5 arrays)");
        return NULL;
    }
    const int column_major = PyObject_IsTrue(args[4]);   /* first: it may run Python code */
    if (column_major < 0) return NULL;
    const int second = args[1] != Py_None;
    /* tuples of the lists' items (owned references: the lists may change while we read them) */
    PyObject *jac = PyList_AsTuple(args[0]), *hes = second ? PyList_AsTuple(args[1]) : NULL;
    Buf b[4], e;
    memset(b, 0, sizeof b);
    memset(&e, 0, sizeof e);
    int64_t *tv = NULL;
    PyObject *result = NULL;
    if (!jac || (second && !hes)) goto done;
    const Py_ssize_t n = PyTuple_GET_SIZE(jac);
    if (n < 1 || n > 4096 || (second && PyTuple_GET_SIZE(hes) != n)) {
        PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.joint_jacobians: 1 to 4096 frames, one Hessian each");
        goto done;
    }
    Py_buffer probe;
    if (PyObject_GetBuffer(args[3], &probe, PyBUF_SIMPLE) != 0) goto done;
    const Py_ssize_t m = probe.len / 8;
    PyBuffer_Release(&probe);
    if (PyObject_GetBuffer(PyTuple_GET_ITEM(jac, 0), &probe, PyBUF_SIMPLE) != 0) goto done;   /* nv from J_0 */
    const Py_ssize_t nv = probe.len / 48;
    PyBuffer_Release(&probe);
    if (pg_get_buffer(args[2], &b[0], n * 36, 0, 0, "AdF") || pg_get_buffer(args[3], &b[1], m, 1, 0, "tv")) goto done;
    tv = malloc(sizeof(int64_t) * (size_t)(m > 0 ? m : 1));   /* a private copy, checked once and used */
    if (!tv) {
        PyErr_NoMemory();
        goto done;
    }
    memcpy(tv, b[1].view.buf, sizeof(int64_t) * (size_t)m);
    int bad = nv < 1 || nv > 4096 || m < 1;
    for (Py_ssize_t j = 0; j < m && !bad; j++) bad = tv[j] < 0 || tv[j] >= nv;
    if (bad) {
        PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.joint_jacobians: bad columns");
        goto done;
    }
    if (pg_get_buffer(args[5], &b[2], n * 6 * m, 0, 1, "J_out") ||
        (second && pg_get_buffer(args[6], &b[3], nv * nv * n * 6, 0, 1, "raw_out")))
        goto done;
    const double *AdF = b[0].view.buf;
    double *J = b[2].view.buf, *raw = second ? b[3].view.buf : NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (pg_get_buffer(PyTuple_GET_ITEM(jac, i), &e, 6 * nv, 0, 0, "Jj[i]")) goto done;
        const double *Jq = e.view.buf, *A = AdF + 36 * i;
        double *Ji = J + 6 * m * i;
        for (int a = 0; a < 6; a++)
            for (Py_ssize_t j = 0; j < m; j++) {
                double s = 0.0;
                for (int c = 0; c < 6; c++) s += A[a * 6 + c] * Jq[c * nv + tv[j]];
                Ji[a * m + j] = s;
            }
        pg_release(&e, 1);
        e.held = 0;
        if (!second) continue;
        if (pg_get_buffer(PyTuple_GET_ITEM(hes, i), &e, 6 * nv * nv, 0, 0, "hessians[i]")) goto done;
        const double *H = e.view.buf;
        for (Py_ssize_t p = 0; p < nv * nv; p++)
            for (int a = 0; a < 6; a++)
                raw[(p * n + i) * 6 + a] = column_major ? H[p * 6 + a] : H[a * nv * nv + p];
        pg_release(&e, 1);
        e.held = 0;
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    pg_release(&e, 1);
    pg_release(b, 4);
    free(tv);
    Py_XDECREF(jac);
    Py_XDECREF(hes);
    return result;
}

/* ---- the numbers of the construction checks (pingrasp.grasp_checks.check_grasp_physics) ---- */

/* cond(B) = σ_max/σ_min of an r × c matrix (r, c ≤ 8) by one-sided Jacobi rotations on the columns of B or Bᵀ,
 * whichever are fewer (their norms converge to the singular values, to high relative accuracy); inf for a zero σ.
 * A filter only: grasp_checks recomputes with LAPACK whatever comes near its threshold. */
static double condition_number(const double *B, int r, int c) {
    const int tall = r >= c, k = tall ? c : r, len = tall ? r : c;   /* k vectors of length len */
    double V[64], amax = 0.0;
    for (int e = 0; e < r * c; e++) amax = fmax(amax, fabs(B[e]));
    if (!(amax > 0.0) || !isfinite(amax)) return INFINITY;   /* zero or not finite: LAPACK decides */
    for (int j = 0; j < k; j++)   /* scaled by the largest entry (cond does not change): no overflow in the sums */
        for (int i = 0; i < len; i++) V[j * 8 + i] = (tall ? B[i * c + j] : B[j * c + i]) / amax;
    /* Jacobi sweeps converge quadratically: ≤ 8 columns need a few; 30 bounds the time for any input. A pair is
     * rotated unless it is orthogonal to 1e-17 (below rounding); the sweeps stop at 1e-15 (a few ulps). */
    for (int sweep = 0; sweep < 30; sweep++) {
        double off = 0.0;
        for (int p = 0; p < k - 1; p++)
            for (int q = p + 1; q < k; q++) {
                double a = 0.0, bb = 0.0, g = 0.0;
                for (int i = 0; i < len; i++) {
                    a += V[p * 8 + i] * V[p * 8 + i];
                    bb += V[q * 8 + i] * V[q * 8 + i];
                    g += V[p * 8 + i] * V[q * 8 + i];
                }
                if (g == 0.0 || fabs(g) <= 1e-17 * sqrt(a * bb)) continue;
                off = fmax(off, fabs(g) / sqrt(a * bb));
                const double zeta = (bb - a) / (2.0 * g);
                const double t = (zeta >= 0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                const double cs = 1.0 / sqrt(1.0 + t * t), sn = cs * t;
                for (int i = 0; i < len; i++) {
                    const double x = V[p * 8 + i], y = V[q * 8 + i];
                    V[p * 8 + i] = cs * x - sn * y;
                    V[q * 8 + i] = sn * x + cs * y;
                }
            }
        if (off < 1e-15) break;
    }
    double lo = INFINITY, hi = 0.0;
    for (int j = 0; j < k; j++) {
        double ss = 0.0;
        for (int i = 0; i < len; i++) ss += V[j * 8 + i] * V[j * 8 + i];
        const double sv = sqrt(ss);
        lo = fmin(lo, sv);
        hi = fmax(hi, sv);
    }
    return lo > 0.0 && isfinite(hi / lo) ? hi / lo : INFINITY;
}

/* cond(B_k) into out[0..k) of the k matrices gathered from J (nJ entries) by the flat indices `gathers` (ng) and
 * their shapes (k × 2, 1 ≤ r, c ≤ 8): the indices are copied before they are checked and used (out may overlap
 * the caller's index arrays). Returns 0, or −1 with a ValueError or MemoryError set. */
static int gathered_conditions(const double *J, Py_ssize_t nJ, const int64_t *gathers_in, Py_ssize_t ng,
                               const int64_t *shapes_in, Py_ssize_t k, double *out, const char *who) {
    int64_t *idx = malloc(sizeof(int64_t) * (size_t)(ng + 2 * k + 1));
    if (!idx) {
        PyErr_NoMemory();
        return -1;
    }
    memcpy(idx, gathers_in, sizeof(int64_t) * (size_t)ng);
    memcpy(idx + ng, shapes_in, sizeof(int64_t) * (size_t)(2 * k));
    const int64_t *gathers = idx, *shapes = idx + ng;
    Py_ssize_t used = 0;   /* the gathers must fit: Σ r_k c_k indices, each into J */
    int bad = 0;
    for (Py_ssize_t j = 0; j < k && !bad; j++) {
        bad = shapes[2 * j] < 1 || shapes[2 * j] > 8 || shapes[2 * j + 1] < 1 || shapes[2 * j + 1] > 8;
        used += bad ? 0 : shapes[2 * j] * shapes[2 * j + 1];
    }
    bad = bad || used != ng;
    for (Py_ssize_t q = 0; q < ng && !bad; q++) bad = gathers[q] < 0 || gathers[q] >= nJ;
    if (bad) {
        free(idx);
        PyErr_Format(PyExc_ValueError, "pingrasp.kernel_c.%s: gathers and shapes do not match J", who);
        return -1;
    }
    double B[64];
    for (Py_ssize_t j = 0, q = 0; j < k; j++) {
        const int r = (int)shapes[2 * j], c = (int)shapes[2 * j + 1];
        for (int e = 0; e < r * c; e++) B[e] = J[gathers[q++]];
        out[j] = condition_number(B, r, c);
    }
    free(idx);
    return 0;
}

/* check_numbers(W, J_B, points, p_B, J, gathers, shapes, values, lo, hi, out) -> None
 *
 * W (n,6) wrenches, J_B (n,6,6), points (n,3), p_B (3,): out[0:6] the resultant Σ_i J_B,iᵀ w_i, out[6:12]
 * Σ_i |w_i| per component, out[12] max_i |p_i − p_B|; values, lo, hi (nv,): out[13] how many values lie outside
 * [lo, hi] (NaN counts); J (flat) with gathers (int64, concatenated flat indices of each B_k) and shapes (k, 2)
 * int64 (r, c ≤ 8): out[14 + k] cond(B_k). */
PyObject *pg_check_numbers(PyObject *Py_UNUSED(self), PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 11) {
        PyErr_SetString(PyExc_TypeError, "pingrasp.kernel_c.check_numbers takes 11 arguments");
        return NULL;
    }
    Py_buffer probe[4];
    Py_ssize_t len[4];
    const int which[4] = {0, 4, 5, 7};   /* W, J, gathers, values: their sizes set the others' */
    for (int i = 0; i < 4; i++) {
        if (PyObject_GetBuffer(args[which[i]], &probe[i], PyBUF_SIMPLE) != 0) return NULL;
        len[i] = probe[i].len / 8;
        PyBuffer_Release(&probe[i]);
    }
    const Py_ssize_t n = len[0] / 6, nJ = len[1], ng = len[2], nv = len[3];
    Py_buffer sp;
    if (PyObject_GetBuffer(args[6], &sp, PyBUF_SIMPLE) != 0) return NULL;
    const Py_ssize_t k = sp.len / 16;
    PyBuffer_Release(&sp);
    Buf b[11];
    memset(b, 0, sizeof b);
    if (n < 1 || n > 4096 || pg_get_buffer(args[0], &b[0], 6 * n, 0, 0, "W") ||
        pg_get_buffer(args[1], &b[1], 36 * n, 0, 0, "J_B") || pg_get_buffer(args[2], &b[2], 3 * n, 0, 0, "points") ||
        pg_get_buffer(args[3], &b[3], 3, 0, 0, "p_B") || pg_get_buffer(args[4], &b[4], nJ, 0, 0, "J") ||
        pg_get_buffer(args[5], &b[5], ng, 1, 0, "gathers") || pg_get_buffer(args[6], &b[6], 2 * k, 1, 0, "shapes") ||
        pg_get_buffer(args[7], &b[7], nv, 0, 0, "values") || pg_get_buffer(args[8], &b[8], nv, 0, 0, "lo") ||
        pg_get_buffer(args[9], &b[9], nv, 0, 0, "hi") || pg_get_buffer(args[10], &b[10], 14 + k, 0, 1, "out")) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.check_numbers: no contacts");
        pg_release(b, 11);
        return NULL;
    }
    const double *W = b[0].view.buf, *JB = b[1].view.buf, *X = b[2].view.buf, *pB = b[3].view.buf,
                 *J = b[4].view.buf, *val = b[7].view.buf, *lo = b[8].view.buf, *hi = b[9].view.buf;
    double *out = b[10].view.buf;
    /* the conditions first: they check the indices, and out may overlap the caller's index arrays */
    double *conds = malloc(sizeof(double) * (size_t)(k + 1));
    if (!conds || gathered_conditions(J, nJ, b[5].view.buf, ng, b[6].view.buf, k, conds, "check_numbers")) {
        if (!conds) PyErr_NoMemory();
        free(conds);
        pg_release(b, 11);
        return NULL;
    }
    memset(out, 0, sizeof(double) * 14);
    double lever = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) {
        const double *w = W + 6 * i, *A = JB + 36 * i, *x = X + 3 * i;
        for (int a = 0; a < 6; a++) {
            for (int c = 0; c < 6; c++) out[c] += w[a] * A[a * 6 + c];
            out[6 + a] += fabs(w[a]);
        }
        const double d0 = x[0] - pB[0], d1 = x[1] - pB[1], d2 = x[2] - pB[2];
        lever = fmax(lever, sqrt(d0 * d0 + d1 * d1 + d2 * d2));
    }
    out[12] = lever;
    for (Py_ssize_t v = 0; v < nv; v++) out[13] += !(val[v] >= lo[v] && val[v] <= hi[v]);
    memcpy(out + 14, conds, sizeof(double) * (size_t)k);
    free(conds);
    pg_release(b, 11);
    Py_RETURN_NONE;
}


/* condition_numbers(J, gathers, shapes, out) -> None
 *
 * cond(B_k) (the Jacobi filter of check_numbers) of K matrices gathered from J (flat): gathers (Σ r_k c_k,) int64,
 * shapes (K, 2) int64 (1 ≤ r, c ≤ 8), out (K,). pingrasp.batch_checks confirms any value near its bound with
 * LAPACK. */
PyObject *pg_condition_numbers(PyObject *Py_UNUSED(self), PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "pingrasp.kernel_c.condition_numbers takes 4 arguments");
        return NULL;
    }
    Py_buffer probe;
    Py_ssize_t len[3];
    for (int i = 0; i < 3; i++) {
        if (PyObject_GetBuffer(args[i], &probe, PyBUF_SIMPLE) != 0) return NULL;
        len[i] = probe.len / 8;
        PyBuffer_Release(&probe);
    }
    const Py_ssize_t nJ = len[0], ng = len[1], k = len[2] / 2;
    Buf b[4];
    memset(b, 0, sizeof b);
    if (k < 1 || pg_get_buffer(args[0], &b[0], nJ, 0, 0, "J") || pg_get_buffer(args[1], &b[1], ng, 1, 0, "gathers") ||
        pg_get_buffer(args[2], &b[2], 2 * k, 1, 0, "shapes") || pg_get_buffer(args[3], &b[3], k, 0, 1, "out")) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.condition_numbers: no matrices");
        pg_release(b, 4);
        return NULL;
    }
    const int err = gathered_conditions(b[0].view.buf, nJ, b[1].view.buf, ng, b[2].view.buf, k, b[3].view.buf,
                                        "condition_numbers");
    pg_release(b, 4);
    if (err) return NULL;
    Py_RETURN_NONE;
}

/* ---- the contacts' given arrays (pingrasp.grasp_lean's bulk reading of normals, forces and compliances) ---- */

/* A float64 C-contiguous array of exactly this type and shape (a "plain" input of grasp_lean), copied to out;
 * returns 1 if so (0: not such an array; the caller takes the general path). */
static int plain_copy(PyObject *obj, PyTypeObject *ndarray, int ndim, const Py_ssize_t *shape, double *out) {
    if (Py_TYPE(obj) != ndarray) return 0;
    Py_buffer v;
    if (PyObject_GetBuffer(obj, &v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) {
        PyErr_Clear();
        return 0;
    }
    const char *f = v.format ? v.format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    int ok = *f == 'd' && f[1] == '\0' && v.ndim == ndim && v.itemsize == 8;
    for (int d = 0; d < ndim && ok; d++) ok = v.shape[d] == shape[d];
    if (ok) memcpy(out, v.buf, (size_t)v.len);
    PyBuffer_Release(&v);
    return ok;
}

static int bounded(const double *x, Py_ssize_t n, double bound) {
    for (Py_ssize_t i = 0; i < n; i++)
        if (!(fabs(x[i]) <= bound)) return 0;   /* NaN fails */
    return 1;
}

/* The given arrays of one contact; returns 0 (general path), else 1, with missing/compliant set. */
static int one_contact(PyObject *c, PyTypeObject *ndarray, Py_ssize_t size, double bound, double *normal,
                       int64_t *given, double *force, int *missing, double *C, int *compliant) {
    static const Py_ssize_t three[1] = {3}, six[2] = {6, 6};
    const Py_ssize_t fshape[1] = {size};
    PyObject *point = PyObject_GetAttrString(c, "point"), *tangent = PyObject_GetAttrString(c, "tangent"),
             *nrm = PyObject_GetAttrString(c, "normal"), *f = PyObject_GetAttrString(c, "force"),
             *Cs = PyObject_GetAttrString(c, "structural_compliance");
    int ok = point && tangent && nrm && f && Cs && point == Py_None && tangent == Py_None;
    if (ok) {
        *given = nrm != Py_None;
        ok = nrm == Py_None || plain_copy(nrm, ndarray, 1, three, normal);
    }
    if (ok) {
        *missing = f == Py_None;
        ok = f == Py_None || (plain_copy(f, ndarray, 1, fshape, force) && bounded(force, size, bound));
    }
    if (ok && Cs != Py_None) {   /* diagonal, non-negative, bounded: symmetric PSD by inspection */
        *compliant = 1;
        ok = plain_copy(Cs, ndarray, 2, six, C) && bounded(C, 36, bound);
        for (int a = 0; a < 6 && ok; a++)
            for (int b = 0; b < 6 && ok; b++) ok = a == b ? C[a * 6 + b] >= 0.0 : C[a * 6 + b] == 0.0;
    }
    Py_XDECREF(point);
    Py_XDECREF(tangent);
    Py_XDECREF(nrm);
    Py_XDECREF(f);
    Py_XDECREF(Cs);
    if (PyErr_Occurred() && PyErr_ExceptionMatches(PyExc_AttributeError))
        PyErr_Clear();   /* a missing attribute: not a plain contact, the general path words it */
    if (PyErr_Occurred()) ok = 0;
    return ok;
}

/* contact_inputs(contacts, ndarray, bounds, bound, normals, given, forces, Cs) -> int
 *
 * contacts: a tuple of pingrasp.Contact; ndarray: numpy.ndarray (the exact type a plain input has); bounds (n_c+1,)
 * int64 the contacts' transmitted-row bounds. Fills normals (n_c,3) and given (n_c,) int64 (0: the frame's +z),
 * forces (n,) and Cs (n_c,6,6) (zeros for rigid contacts). Returns −1 when a contact gives a point or a tangent, an
 * array that is not a float64 one of its shape, a value beyond ±bound or NaN, a compliance that is not diagonal and
 * non-negative, or forces for some contacts only (the general path handles and words these); else
 * 1·(forces given) + 2·(a compliance given). */
PyObject *pg_contact_inputs(PyObject *Py_UNUSED(self), PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 8 || !PyTuple_Check(args[0]) || !PyType_Check(args[1])) {
        PyErr_SetString(PyExc_TypeError, "pingrasp.kernel_c.contact_inputs takes (tuple, type, 6 arrays/numbers)");
        return NULL;
    }
    const Py_ssize_t nc = PyTuple_GET_SIZE(args[0]);
    const double bound = PyFloat_AsDouble(args[3]);
    if (PyErr_Occurred()) return NULL;
    if (nc < 1 || nc > 4096) {
        PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.contact_inputs: 1 to 4096 contacts");
        return NULL;
    }
    Buf b[5];
    memset(b, 0, sizeof b);
    if (pg_get_buffer(args[2], &b[0], nc + 1, 1, 0, "bounds")) {
        pg_release(b, 5);
        return NULL;
    }
    int64_t *bd = malloc(sizeof(int64_t) * (size_t)(nc + 1));   /* a private copy: reading a contact's attributes
                                                                   * runs Python code, which may rewrite the caller's */
    if (!bd) {
        pg_release(b, 5);
        return PyErr_NoMemory();
    }
    memcpy(bd, b[0].view.buf, sizeof(int64_t) * (size_t)(nc + 1));
    int bad = bd[0] != 0;
    for (Py_ssize_t i = 0; i < nc && !bad; i++) bad = bd[i + 1] - bd[i] < 1 || bd[i + 1] - bd[i] > 6;
    if (bad || pg_get_buffer(args[4], &b[1], 3 * nc, 0, 1, "normals") ||
        pg_get_buffer(args[5], &b[2], nc, 1, 1, "given") || pg_get_buffer(args[6], &b[3], bd[nc], 0, 1, "forces") ||
        pg_get_buffer(args[7], &b[4], 36 * nc, 0, 1, "Cs")) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.contact_inputs: bad bounds");
        free(bd);
        pg_release(b, 5);
        return NULL;
    }
    double *N = b[1].view.buf, *F = b[3].view.buf, *Cs = b[4].view.buf;
    int64_t *given = b[2].view.buf;
    memset(Cs, 0, sizeof(double) * 36 * nc);
    int missing = 0, compliant = 0, ok = 1;
    for (Py_ssize_t i = 0; i < nc && ok; i++) {
        int miss = 0;
        ok = one_contact(PyTuple_GET_ITEM(args[0], i), (PyTypeObject *)args[1], bd[i + 1] - bd[i], bound, N + 3 * i,
                         given + i, F + bd[i], &miss, Cs + 36 * i, &compliant);
        missing += miss;
    }
    free(bd);
    pg_release(b, 5);
    if (PyErr_Occurred()) return NULL;   /* not an AttributeError (an interrupt, no memory): the caller's to see */
    if (!ok || (missing && missing != nc)) return PyLong_FromLong(-1);
    return PyLong_FromLong((missing ? 0 : 1) + (compliant ? 2 : 0));
}

/* ---- the object pose (pingrasp.grasp_lean.pose_parts' test, the same operations in the same order) ---- */

/* rigid_pose(M, bound) -> int: for a float64 4×4 M, 1 if it is a rigid transform to round-off (finite, bottom row
 * [0, 0, 0, 1], |t| ≤ bound, det R ≥ 0, max |RᵀR − I| < 1.5e-16 in these sums), 2 if that error is below 7e-16
 * (numpy's own error decides), 0 otherwise (the general path words the error). */
PyObject *pg_rigid_pose(PyObject *Py_UNUSED(self), PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "pingrasp.kernel_c.rigid_pose takes 2 arguments");
        return NULL;
    }
    const double bound = PyFloat_AsDouble(args[1]);
    if (PyErr_Occurred()) return NULL;
    Buf b;
    memset(&b, 0, sizeof b);
    if (pg_get_buffer(args[0], &b, 16, 0, 0, "M")) {
        pg_release(&b, 1);
        return NULL;
    }
    double M[16];
    memcpy(M, b.view.buf, sizeof M);
    pg_release(&b, 1);
    const double a = M[0], bb = M[1], c = M[2], x = M[3], d = M[4], e = M[5], f = M[6], y = M[7], g = M[8], h = M[9],
                 i = M[10], z = M[11];
    int finite = 1;
    for (int k = 0; k < 12; k++) finite = finite && isfinite(M[k]);
    if (!finite || M[12] != 0.0 || M[13] != 0.0 || M[14] != 0.0 || M[15] != 1.0 ||
        !(fmax(fmax(fabs(x), fabs(y)), fabs(z)) <= bound) ||
        !(a * (e * i - f * h) - bb * (d * i - f * g) + c * (d * h - e * g) >= 0))
        return PyLong_FromLong(0);
    const double err[6] = {fabs(a * a + d * d + g * g - 1.0), fabs(bb * bb + e * e + h * h - 1.0),
                           fabs(c * c + f * f + i * i - 1.0), fabs(a * bb + d * e + g * h), fabs(a * c + d * f + g * i),
                           fabs(bb * c + e * f + h * i)};
    double worst = 0.0;
    for (int k = 0; k < 6; k++) worst = fmax(worst, err[k]);
    return PyLong_FromLong(worst < 1.5e-16 ? 1 : worst < 7e-16 ? 2 : 0);
}

/* ---- K_θ's validation (pingrasp.validation.certified_cholesky's test) ---- */
/* √Σ x² of n entries, scaled by the largest |x| (no overflow or underflow near the ends of the float range: BLAS
 * dnrm2's purpose, which pingrasp.validation.certified_cholesky uses). */
static double scaled_norm(const double *x, long n) {
    double amax = 0.0, ss = 0.0;
    for (long i = 0; i < n; i++) amax = fmax(amax, fabs(x[i]));
    if (!(amax > 0.0) || !isfinite(amax)) return amax;
    for (long i = 0; i < n; i++) ss += (x[i] / amax) * (x[i] / amax);
    return amax * sqrt(ss);
}

/* certified_positive_definite(K) -> bool
 *
 * K (m,m) finite, exactly symmetric, Σ K² in (0, 1e300), and positive definite by the certificate of
 * pingrasp.validation.certified_cholesky: ‖L‖_F ‖L⁻¹‖_F < √(0.5e12) proves λ_min > 2e-12 λ_max. False means only
 * that this test cannot tell (the caller's eigenvalue test decides and words the error). */
PyObject *pg_certified_positive_definite(PyObject *Py_UNUSED(self), PyObject *arg) {
    Py_buffer probe;
    if (PyObject_GetBuffer(arg, &probe, PyBUF_SIMPLE) != 0) return NULL;
    const Py_ssize_t count = probe.len / 8;
    PyBuffer_Release(&probe);
    long m = (long)sqrt((double)count);
    while (m * m > count) m--;
    while ((m + 1) * (m + 1) <= count) m++;
    if (m < 1 || m * m != count || m > PG_MAX_JOINTS) Py_RETURN_FALSE;   /* larger: numpy's own test (O(m³)) */
    Buf b;
    memset(&b, 0, sizeof b);
    if (pg_get_buffer(arg, &b, count, 0, 0, "K")) {
        pg_release(&b, 1);
        return NULL;
    }
    const double *K = b.view.buf;
    int ok = 1;
    double ss = 0.0;
    for (long i = 0; i < m && ok; i++)
        for (long j = 0; j < m && ok; j++) {
            ok = isfinite(K[i * m + j]) && K[i * m + j] == K[j * m + i];
            ss += K[i * m + j] * K[i * m + j];
        }
    ok = ok && ss > 0.0 && ss < 1e300;
    double *L = ok ? malloc(sizeof(double) * 2 * (size_t)(m * m)) : NULL;
    if (ok && !L) {
        pg_release(&b, 1);
        return PyErr_NoMemory();
    }
    if (ok && cholesky(K, L, (int)m)) ok = 0;
    if (ok) {   /* Li = L⁻¹ (lower), column by column: L Li[:, j] = e_j */
        double *Li = L + m * m;
        memset(Li, 0, sizeof(double) * m * m);
        for (long j = 0; j < m; j++)
            for (long i = j; i < m; i++) {
                double s = i == j ? 1.0 : 0.0;
                for (long p = j; p < i; p++) s -= L[i * m + p] * Li[p * m + j];
                Li[i * m + j] = s / L[i * m + i];
            }
        ok = scaled_norm(L, m * m) * scaled_norm(Li, m * m) < 707106.78;
    }
    free(L);
    pg_release(&b, 1);
    return PyBool_FromLong(ok);
}
