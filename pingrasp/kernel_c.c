/* pingrasp.kernel_c: the exact stiffness of one spatial grasp in one call (issue 11); also a matrix grasp's K_b
 * (first_order) and batch_stiffness's block elimination grasp by grasp (solve_batch), from the same two blocks.
 *
 * What pingrasp.stiffness computes with ~40 numpy and LAPACK calls (each costing microseconds, more than the
 * arithmetic at these sizes) is done here in plain loops: the geometric terms G, W_θx, W_xx (docs/exact-stiffness.md
 * §0), K_b = Dᵀ (B K_θ⁻¹ Bᵀ + C̃)⁻¹ D (thesis eq. 3.22), K_e = W_xx − Nᵀ 𝒦⁻¹ N by block elimination (docs §6;
 * K_e = K_b + K_J, eq. 3.35) and K_p = Hᵀ (H C_f Hᵀ)⁻¹ H (eq. 3.21). The formulas, their order and their tests
 * (Cholesky pivots) are those of pingrasp.stiffness.StiffnessTerms.solve, which stays the reference: the tests
 * compare the two on many grasps (tests/test_kernel.py). Every case this kernel does not cover — a K_θ + G or a
 * contact compliance that is not positive definite (buckling, locking), non-finite results — returns a status and
 * the caller takes the numpy path, which words the errors and warnings.
 *
 * Arrays are C-contiguous float64 (int64 for indices), row-major, checked here by their entry counts (their shapes
 * are the caller's, pingrasp/kernel.py).
 * No BLAS: m, n ≤ a few tens, where the loops beat the call overhead of a BLAS routine.
 */
#include "kernel_c_linalg.h"

/* A C-contiguous buffer of `count` float64 (or int64, if is_int) items, writable if asked; else a ValueError. */
int pg_get_buffer(PyObject *obj, Buf *b, Py_ssize_t count, int is_int, int writable, const char *name) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, &b->view, flags) != 0) return -1;
    b->held = 1;
    const char *f = b->view.format ? b->view.format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    const int kind = is_int ? (*f == 'l' || *f == 'q') : *f == 'd';
    if (!(kind && f[1] == '\0' && b->view.itemsize == 8 && b->view.len == count * 8)) {
        PyErr_Format(PyExc_ValueError, "pingrasp.kernel_c: %s must hold %zd contiguous %s entries", name, count,
                     is_int ? "int64" : "float64");
        return -1;
    }
    return 0;
}

void pg_release(Buf *bufs, int n) {
    for (int i = 0; i < n; i++)
        if (bufs[i].held) PyBuffer_Release(&bufs[i].view);
}

/* Σ_i Q_iᵀ Γ(w_i) Q_i ((m+6)²) with Q_i = [J_i, −A_i] (6 × (m+6)) and Γ(w) = [[0, f̂], [0, ½ m̂]] (docs §0):
 * G = w_dJ + its [:m, :m] block, W_θx its [:m, m:] block, W_xx its symmetrised [m:, m:] block
 * (pingrasp.grasp_matrices.ContactMatrices.geometric_terms). */
static void gamma_products(const double *J, const double *A, const double *W, int nc, int m, double *P,
                           double *Q, double *GQ) {
    const int k = m + 6;
    memset(P, 0, sizeof(double) * (size_t)k * k);
    for (int i = 0; i < nc; i++) {
        const double *Ji = J + (size_t)i * 6 * m, *Ai = A + (size_t)i * 36, *w = W + (size_t)i * 6;
        for (int a = 0; a < 6; a++) {
            for (int j = 0; j < m; j++) Q[a * k + j] = Ji[a * m + j];
            for (int j = 0; j < 6; j++) Q[a * k + m + j] = -Ai[a * 6 + j];
        }
        /* rows 0–2 of Γ Q: f̂ Q[3:6]; rows 3–5: ½ m̂ Q[3:6]; f̂ = [[0, −f2, f1], [f2, 0, −f0], [−f1, f0, 0]] */
        const double *q3 = Q + 3 * k, *q4 = Q + 4 * k, *q5 = Q + 5 * k;
        const double f0 = w[0], f1 = w[1], f2 = w[2], t0 = 0.5 * w[3], t1 = 0.5 * w[4], t2 = 0.5 * w[5];
        for (int j = 0; j < k; j++) {
            GQ[0 * k + j] = -f2 * q4[j] + f1 * q5[j];
            GQ[1 * k + j] = f2 * q3[j] - f0 * q5[j];
            GQ[2 * k + j] = -f1 * q3[j] + f0 * q4[j];
            GQ[3 * k + j] = -t2 * q4[j] + t1 * q5[j];
            GQ[4 * k + j] = t2 * q3[j] - t0 * q5[j];
            GQ[5 * k + j] = -t1 * q3[j] + t0 * q4[j];
        }
        gemm_tn(Q, GQ, P, 6, k, k, 1);
    }
}


/* ---- K_b (eq. 3.22): Z = K_θ⁻¹ Bᵀ (m × n), S = B Z + C̃, K_c = S⁻¹, y = K_c D, K_b = Dᵀ y (symmetrised); C may be
 * NULL (rigid). Workspace: LK (m²), S and Ls (n²). Returns ST_OK, ST_JOINT_NOT_PD or ST_CONTACT_B. ---- */
static int first_order_block(const double *B, const double *D, const double *C, const double *K, long n, long m,
                             double *LK, double *Z, double *S, double *Ls, double *Kc, double *y, double *Kb) {
    if (cholesky(K, LK, (int)m)) return ST_JOINT_NOT_PD;
    for (long i = 0; i < m; i++)
        for (long r = 0; r < n; r++) Z[i * n + r] = B[r * m + i];
    cholesky_solve(LK, Z, (int)m, (int)n);
    gemm_nn(B, Z, S, (int)n, (int)m, (int)n, 0);
    if (C)
        for (long p = 0; p < n * n; p++) S[p] += C[p];
    if (cholesky(S, Ls, (int)n) || !pivots_positive(Ls, S, (int)n)) return ST_CONTACT_B;
    memset(Kc, 0, sizeof(double) * n * n);
    for (long r = 0; r < n; r++) Kc[r * n + r] = 1.0;
    cholesky_solve(Ls, Kc, (int)n, (int)n);
    gemm_nn(Kc, D, y, (int)n, (int)n, 6, 0);
    gemm_tn(D, y, Kb, (int)n, 6, 6, 0);
    symmetrise6(Kb);
    return ST_OK;
}

/* ---- K_e (docs §6) for W = K_θ + G ≻ 0: Z = W⁻¹ [Bᵀ, W_θx] (m × (n+6)), S = C̃ + B W⁻¹ Bᵀ ≻ 0,
 * y = S⁻¹ (B W⁻¹ W_θx + D), motion = W⁻¹Bᵀ y − W⁻¹W_θx, K_e = W_θxᵀ motion + W_xx + Dᵀ y (symmetrised). C may be
 * NULL. Workspace: LK (m²), Z (m(n+6)), BZ (n(n+6)), S, Ls (n²), y, rhs (6n). Returns ST_OK,
 * ST_GEOMETRIC_NOT_PD or ST_CONTACT_E. ---- */
static int second_order_block(const double *B, const double *D, const double *C, const double *K, const double *G,
                              const double *Wtx, const double *Wxx, long n, long m, double *LK, double *Z, double *BZ,
                              double *S, double *Ls, double *y, double *rhs, double *motion, double *Ke) {
    const long nr = n + 6;
    for (long p = 0; p < m * m; p++) LK[p] = K[p] + G[p];
    if (cholesky(LK, LK, (int)m)) return ST_GEOMETRIC_NOT_PD;
    for (long i = 0; i < m; i++) {
        for (long r = 0; r < n; r++) Z[i * nr + r] = B[r * m + i];
        for (long j = 0; j < 6; j++) Z[i * nr + n + j] = Wtx[i * 6 + j];
    }
    cholesky_solve(LK, Z, (int)m, (int)nr);
    gemm_nn(B, Z, BZ, (int)n, (int)m, (int)nr, 0);   /* [B W⁻¹Bᵀ, B W⁻¹W_θx] */
    for (long r = 0; r < n; r++) {
        for (long c = 0; c < n; c++) S[r * n + c] = BZ[r * nr + c] + (C ? C[r * n + c] : 0.0);
        for (long j = 0; j < 6; j++) rhs[r * 6 + j] = BZ[r * nr + n + j] + D[r * 6 + j];
    }
    if (cholesky(S, Ls, (int)n) || !pivots_positive(Ls, S, (int)n)) return ST_CONTACT_E;
    memcpy(y, rhs, sizeof(double) * n * 6);
    cholesky_solve(Ls, y, (int)n, 6);
    for (long i = 0; i < m; i++) {   /* motion = W⁻¹Bᵀ y − W⁻¹W_θx */
        double *mi = motion + i * 6;
        const double *zi = Z + i * nr;
        for (long j = 0; j < 6; j++) mi[j] = -zi[n + j];
        for (long r = 0; r < n; r++)
            for (long j = 0; j < 6; j++) mi[j] += zi[r] * y[r * 6 + j];
    }
    gemm_tn(Wtx, motion, Ke, (int)m, 6, 6, 0);
    for (long p = 0; p < 36; p++) Ke[p] += Wxx[p];
    gemm_tn(D, y, Ke, (int)n, 6, 6, 1);
    symmetrise6(Ke);
    return ST_OK;
}

typedef struct {
    long nc, m, nv, n;
    int geometric, factored;
    const double *J, *A, *W, *C, *K, *raw, *AdF, *dJ;
    const int64_t *rows, *gather;
    double *out;
} Problem;

/* The numbers (no Python objects: runs without the GIL). Returns a status (ST_*). */
static int compute(const Problem *pb) {
    const long nc = pb->nc, m = pb->m, n = pb->n, k6 = 6 * nc, k = m + 6, nr = n + 6;
    const int geometric = pb->geometric;
    const double *J = pb->J, *A = pb->A, *W = pb->W, *C = pb->C, *K = pb->K;
    const int64_t *rows = pb->rows;
    double *Kp = pb->out, *Kb = Kp + k6 * k6, *KJ = Kb + 36, *Ke = KJ + 36, *motion = Ke + 36;
    /* workspace: B, D, LK, Z, S, Ls, Kc, y, P, Q, GQ, G, Wtx, Wxx, v, rhs, BZ */
    size_t ws = (size_t)(n * m + n * 6 + m * m + m * nr + 3 * n * n + n * 6 + k * k + 12 * k + m * m + m * 6 + 36 +
                         k6 + n * 6 + n * nr);
    double *w = malloc(sizeof(double) * ws);
    if (!w) return ST_NO_MEMORY;
    double *B = w, *D = B + n * m, *LK = D + n * 6, *Z = LK + m * m, *S = Z + m * nr, *Ls = S + n * n,
           *Kc = Ls + n * n, *y = Kc + n * n, *P = y + n * 6, *Q = P + k * k, *GQ = Q + 6 * k, *G = GQ + 6 * k,
           *Wtx = G + m * m, *Wxx = Wtx + m * 6, *v = Wxx + 36, *rhs = v + k6, *BZ = rhs + n * 6;
    int status = ST_OK;
    for (long r = 0; r < n; r++) {   /* B = H J_θ, D = H ^P_BJ (eqs. 3.16–3.17, 1.4) */
        memcpy(B + r * m, J + rows[r] * m, sizeof(double) * m);
        memcpy(D + r * 6, A + rows[r] * 6, sizeof(double) * 6);
    }
    status = first_order_block(B, D, C, K, n, m, LK, Z, S, Ls, Kc, y, Kb);
    if (status) goto done;
    memset(Kp, 0, sizeof(double) * k6 * k6);   /* K_p = Hᵀ K_c H (eq. 3.21) */
    for (long r = 0; r < n; r++)
        for (long c = 0; c < n; c++) Kp[rows[r] * k6 + rows[c]] = Kc[r * n + c];
    if (!geometric) {   /* K_e = K_b; the joint motion −x = K_θ⁻¹ Bᵀ y */
        memcpy(Ke, Kb, sizeof(double) * 36);
        memset(KJ, 0, sizeof(double) * 36);
        gemm_nn(Z, y, motion, (int)m, (int)n, 6, 0);
        goto finite;
    }
    /* ---- the geometric terms (docs/exact-stiffness.md §0) ---- */
    gamma_products(J, A, W, (int)nc, (int)m, P, Q, GQ);
    if (pb->factored) {   /* ⟨w_i, dJ_i⟩ = ⟨Ad_iᵀ w_i, T_i⟩: v_i = Ad_iᵀ w_i, then m² dot products with raw's rows */
        const double *raw = pb->raw, *AdF = pb->AdF;
        const int64_t *gather = pb->gather;
        for (long i = 0; i < nc; i++) gemm_tn(AdF + i * 36, W + i * 6, v + i * 6, 6, 6, 1, 0);
        for (long p = 0; p < m * m; p++) {
            G[p] = dot(raw + gather[p] * k6, v, k6);
        }
    } else {   /* Σ_i Σ_a w_ia dJ[i, a] */
        const double *dJ = pb->dJ;
        memset(G, 0, sizeof(double) * m * m);
        for (long q = 0; q < k6; q++) {
            const double wq = W[q], *d = dJ + q * m * m;
            if (wq != 0.0)
                for (long p = 0; p < m * m; p++) G[p] += wq * d[p];
        }
    }
    for (long i = 0; i < m; i++)
        for (long j = 0; j < m; j++) G[i * m + j] += P[i * k + j];
    for (long i = 0; i < m; i++)
        for (long j = 0; j < 6; j++) Wtx[i * 6 + j] = P[i * k + m + j];
    for (long i = 0; i < 6; i++)
        for (long j = 0; j < 6; j++) Wxx[i * 6 + j] = 0.5 * (P[(m + i) * k + m + j] + P[(m + j) * k + m + i]);
    /* ---- K_e (docs §6): W = K_θ + G ≻ 0, Z = W⁻¹ [Bᵀ, W_θx], S = C̃ + B W⁻¹ Bᵀ ≻ 0, y = S⁻¹ (B W⁻¹ W_θx + D),
     *      motion = W⁻¹Bᵀ y − W⁻¹W_θx, K_e = W_θxᵀ motion + W_xx + Dᵀ y ---- */
    status = second_order_block(B, D, C, K, G, Wtx, Wxx, n, m, LK, Z, BZ, S, Ls, y, rhs, motion, Ke);
    if (status) goto done;
    for (long p = 0; p < 36; p++) KJ[p] = Ke[p] - Kb[p];
finite: {
        double s = 0.0;
        for (long p = 0; p < k6 * k6; p++) s += Kp[p];
        for (long p = 0; p < 36; p++) s += Ke[p];
        if (!isfinite(s)) status = ST_NOT_FINITE;
    }
done:
    free(w);
    return status;
}


/* stiffness(nc, m, nv, geometric, J, A, W, rows, C, K, raw, gather, AdF, dJ, out) -> status
 *
 * J (nc,6,m) contact Jacobians; A (nc,6,6) ^P_BJ_i; W (nc,6) wrenches; rows (n,) int64 transmitted rows of the
 * 6nc stacked vector (spatial, signs +1); C (n,n) C̃; K (m,m) K_θ (factored here: a Cholesky of 16×16 costs less
 * than handing over LAPACK's column-major factor); the second-order data, when geometric: either raw (nv², nc, 6),
 * the joints' LOCAL Hessians, with gather (m,m) flat indices and AdF (nc,6,6) the frames' joint adjoints
 * (pingrasp.kinematics.JointHessians: ⟨w_i, dJ_i⟩ = ⟨Ad_iᵀ w_i, T_i⟩), or dJ (nc,6,m,m) itself (raw None).
 * out: (6nc)² + 3·36 + 6m floats: K_p, K_b, K_J, K_e, joint motion (m × 6).
 */
static PyObject *stiffness(PyObject *Py_UNUSED(self), PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 15) {
        PyErr_SetString(PyExc_TypeError, "pingrasp.kernel_c.stiffness takes 15 arguments");
        return NULL;
    }
    const long nc = PyLong_AsLong(args[0]), m = PyLong_AsLong(args[1]), nv = PyLong_AsLong(args[2]);
    if (PyErr_Occurred()) return NULL;
    const int geometric = PyObject_IsTrue(args[3]);
    if (geometric < 0) return NULL;
    if (nc < 1 || m < 1 || nv < 1 || nc > PG_MAX_CONTACTS || m > PG_MAX_JOINTS || nv > PG_MAX_JOINTS) {
        PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.stiffness: sizes out of range");
        return NULL;
    }
    Buf b[12];
    memset(b, 0, sizeof b);
    PyObject *rows_obj = args[7];
    Py_buffer probe;
    if (PyObject_GetBuffer(rows_obj, &probe, PyBUF_C_CONTIGUOUS) != 0) return NULL;
    const long n = (long)(probe.len / 8);
    PyBuffer_Release(&probe);
    const int factored = geometric && args[10] != Py_None;
    const int has_dJ = geometric && !factored;
    const long k6 = 6 * nc;
    if (n < 1 || n > k6 ||
        pg_get_buffer(args[4], &b[0], nc * 6 * m, 0, 0, "J") || pg_get_buffer(args[5], &b[1], nc * 36, 0, 0, "A") ||
        pg_get_buffer(args[6], &b[2], k6, 0, 0, "W") || pg_get_buffer(rows_obj, &b[3], n, 1, 0, "rows") ||
        pg_get_buffer(args[8], &b[4], n * n, 0, 0, "C") || pg_get_buffer(args[9], &b[5], m * m, 0, 0, "K") ||
        (factored && (pg_get_buffer(args[10], &b[7], nv * nv * k6, 0, 0, "raw") ||
                      pg_get_buffer(args[11], &b[8], m * m, 1, 0, "gather") ||
                      pg_get_buffer(args[12], &b[9], nc * 36, 0, 0, "AdF"))) ||
        (has_dJ && pg_get_buffer(args[13], &b[10], k6 * m * m, 0, 0, "dJ")) ||
        pg_get_buffer(args[14], &b[11], k6 * k6 + 3 * 36 + 6 * m, 0, 1, "out")) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.stiffness: bad row count");
        pg_release(b, 12);
        return NULL;
    }
    const double *J = b[0].view.buf, *A = b[1].view.buf, *W = b[2].view.buf, *C = b[4].view.buf,
                 *K = b[5].view.buf;
    /* the indices are copied before they are checked and used without the GIL: another thread may write to the
     * caller's arrays meanwhile (garbage numbers at worst, never an index out of range) */
    int64_t *idx = malloc(sizeof(int64_t) * (size_t)(n + (factored ? m * m : 0)));
    if (!idx) {
        pg_release(b, 12);
        return PyErr_NoMemory();
    }
    memcpy(idx, b[3].view.buf, sizeof(int64_t) * n);
    if (factored) memcpy(idx + n, b[8].view.buf, sizeof(int64_t) * m * m);
    const char *bad = NULL;
    for (long r = 0; r < n && !bad; r++)
        if (idx[r] < 0 || idx[r] >= k6) bad = "pingrasp.kernel_c.stiffness: a row index is out of range";
    for (long p = 0; factored && p < m * m && !bad; p++)
        if (idx[n + p] < 0 || idx[n + p] >= nv * nv)
            bad = "pingrasp.kernel_c.stiffness: a gather index is out of range";
    if (bad) {
        free(idx);
        pg_release(b, 12);
        PyErr_SetString(PyExc_ValueError, bad);
        return NULL;
    }
    Problem pb = {nc, m, nv, n, geometric, factored, J, A, W, C, K,
                  factored ? b[7].view.buf : NULL, factored ? b[9].view.buf : NULL,
                  has_dJ ? b[10].view.buf : NULL, idx, factored ? idx + n : NULL, b[11].view.buf};
    int status;
    Py_BEGIN_ALLOW_THREADS
    status = compute(&pb);
    Py_END_ALLOW_THREADS
    free(idx);
    pg_release(b, 12);
    if (status == ST_NO_MEMORY) return PyErr_NoMemory();
    return PyLong_FromLong(status);
}



/* first_order(B, D, C, K, scatter, nd, out) -> status (0, ST_JOINT_NOT_PD, ST_CONTACT_B)
 *
 * The K_b of a matrix grasp (pingrasp.matrix_stiffness.matrix_stiffness_parts): B (n,m) = H J_θ, D (n,6) = H ^P_BJ,
 * C (n,n) = C̃ or None, K (m,m) K_θ, scatter (n²,) int64 the flat positions of K_c's entries in K_p (nd × nd).
 * out (nd² + 36 + 6m): K_p, K_b, the joint motion K_θ⁻¹ Bᵀ K_c D (m × 6). */
static PyObject *first_order(PyObject *Py_UNUSED(self), PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 7) {
        PyErr_SetString(PyExc_TypeError, "pingrasp.kernel_c.first_order takes 7 arguments");
        return NULL;
    }
    const long nd = PyLong_AsLong(args[5]);
    if (PyErr_Occurred()) return NULL;
    Py_buffer probe[2];
    if (PyObject_GetBuffer(args[1], &probe[0], PyBUF_SIMPLE) != 0) return NULL;
    const long n = (long)(probe[0].len / 48);
    PyBuffer_Release(&probe[0]);
    if (PyObject_GetBuffer(args[0], &probe[1], PyBUF_SIMPLE) != 0) return NULL;
    const long m = n > 0 ? (long)(probe[1].len / 8 / n) : 0;
    PyBuffer_Release(&probe[1]);
    if (n < 1 || m < 1 || n > 4096 || m > 4096 || nd < 1 || nd > 4096) {
        PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.first_order: sizes out of range");
        return NULL;
    }
    Buf b[6];
    memset(b, 0, sizeof b);
    const int has_C = args[2] != Py_None;
    if (pg_get_buffer(args[0], &b[0], n * m, 0, 0, "B") || pg_get_buffer(args[1], &b[1], n * 6, 0, 0, "D") ||
        (has_C && pg_get_buffer(args[2], &b[2], n * n, 0, 0, "C")) || pg_get_buffer(args[3], &b[3], m * m, 0, 0, "K") ||
        pg_get_buffer(args[4], &b[4], n * n, 1, 0, "scatter") ||
        pg_get_buffer(args[6], &b[5], nd * nd + 36 + 6 * m, 0, 1, "out")) {
        pg_release(b, 6);
        return NULL;
    }
    /* workspace, and a private copy of scatter, checked once and used (out may overlap the caller's array) */
    double *w = malloc(sizeof(double) * (size_t)(m * m + m * n + 3 * n * n + n * 6) + sizeof(int64_t) * n * n);
    if (!w) {
        pg_release(b, 6);
        return PyErr_NoMemory();
    }
    int64_t *scatter = (int64_t *)(w + m * m + m * n + 3 * n * n + n * 6);
    memcpy(scatter, b[4].view.buf, sizeof(int64_t) * n * n);
    for (long p = 0; p < n * n; p++)
        if (scatter[p] < 0 || scatter[p] >= nd * nd) {
            free(w);
            pg_release(b, 6);
            PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.first_order: a scatter index is out of range");
            return NULL;
        }
    double *LK = w, *Z = LK + m * m, *S = Z + m * n, *Ls = S + n * n, *Kc = Ls + n * n, *y = Kc + n * n;
    double *Kp = b[5].view.buf, *Kb = Kp + nd * nd, *motion = Kb + 36;
    int status = first_order_block(b[0].view.buf, b[1].view.buf, has_C ? b[2].view.buf : NULL, b[3].view.buf, n, m,
                                   LK, Z, S, Ls, Kc, y, Kb);
    if (!status) {
        memset(Kp, 0, sizeof(double) * nd * nd);
        for (long p = 0; p < n * n; p++) Kp[scatter[p]] = Kc[p];
        gemm_nn(Z, y, motion, (int)m, (int)n, 6, 0);
    }
    free(w);
    pg_release(b, 6);
    return PyLong_FromLong(status);
}


/* solve_batch(N, n, m, B, D, C, K, G, Wtx, Wxx, Kb, Ke, motion, status) -> None
 *
 * pingrasp.batch's block elimination, grasp by grasp: B (N,n,m), D (N,n,6), C (n,n), K (m,m) or (N,m,m);
 * the second order, or all three None: G (N,m,m), Wtx (N,m,6), Wxx (N,6,6). Writes K_b, K_e (N,6,6), the joint
 * motion (N,m,6) and status (N,) int64 per grasp: 0, ST_JOINT_NOT_PD, ST_CONTACT_B, ST_GEOMETRIC_NOT_PD (K_e is
 * the caller's: its dense route) or ST_CONTACT_E. Without the GIL: there are no indices, so a concurrent write to the
 * inputs gives garbage numbers, never an access out of range. */
static PyObject *solve_batch(PyObject *Py_UNUSED(self), PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 14) {
        PyErr_SetString(PyExc_TypeError, "pingrasp.kernel_c.solve_batch takes 14 arguments");
        return NULL;
    }
    const long N = PyLong_AsLong(args[0]), n = PyLong_AsLong(args[1]), m = PyLong_AsLong(args[2]);
    if (PyErr_Occurred()) return NULL;
    if (N < 1 || n < 1 || m < 1 || N > 10000000 || n > 4096 || m > 4096) {
        PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.solve_batch: sizes out of range");
        return NULL;
    }
    Py_buffer probe;
    Py_ssize_t nC, nK;
    if (PyObject_GetBuffer(args[5], &probe, PyBUF_SIMPLE) != 0) return NULL;
    nC = probe.len / 8;
    PyBuffer_Release(&probe);
    if (PyObject_GetBuffer(args[6], &probe, PyBUF_SIMPLE) != 0) return NULL;
    nK = probe.len / 8;
    PyBuffer_Release(&probe);
    const int perK = nK != m * m, second = args[7] != Py_None;
    if (nC != n * n) {
        PyErr_SetString(PyExc_ValueError, "pingrasp.kernel_c.solve_batch: C must be n × n (one for all grasps)");
        return NULL;
    }
    Buf b[11];
    memset(b, 0, sizeof b);
    if (pg_get_buffer(args[3], &b[0], N * n * m, 0, 0, "B") || pg_get_buffer(args[4], &b[1], N * n * 6, 0, 0, "D") ||
        pg_get_buffer(args[5], &b[2], n * n, 0, 0, "C") ||
        pg_get_buffer(args[6], &b[3], perK ? N * m * m : m * m, 0, 0, "K") ||
        (second && (pg_get_buffer(args[7], &b[4], N * m * m, 0, 0, "G") ||
                    pg_get_buffer(args[8], &b[5], N * m * 6, 0, 0, "Wtx") ||
                    pg_get_buffer(args[9], &b[6], N * 36, 0, 0, "Wxx"))) ||
        pg_get_buffer(args[10], &b[7], N * 36, 0, 1, "Kb") || pg_get_buffer(args[11], &b[8], N * 36, 0, 1, "Ke") ||
        pg_get_buffer(args[12], &b[9], N * m * 6, 0, 1, "motion") ||
        pg_get_buffer(args[13], &b[10], N, 1, 1, "status")) {
        pg_release(b, 11);
        return NULL;
    }
    const long nr = n + 6;
    double *w = malloc(sizeof(double) * (size_t)(m * m + m * nr + n * nr + 3 * n * n + 2 * n * 6));
    if (!w) {
        pg_release(b, 11);
        return PyErr_NoMemory();
    }
    double *LK = w, *Z = LK + m * m, *BZ = Z + m * nr, *S = BZ + n * nr, *Ls = S + n * n, *Kc = Ls + n * n,
           *y = Kc + n * n, *rhs = y + n * 6;
    const double *B = b[0].view.buf, *D = b[1].view.buf, *C = b[2].view.buf, *K = b[3].view.buf;
    double *Kb = b[7].view.buf, *Ke = b[8].view.buf, *motion = b[9].view.buf;
    int64_t *status = b[10].view.buf;
    Py_BEGIN_ALLOW_THREADS
    for (long g = 0; g < N; g++) {
        const double *Bg = B + g * n * m, *Dg = D + g * n * 6, *Cg = C,
                     *Kg = perK ? K + g * m * m : K;
        double *mg = motion + g * m * 6;
        int st = first_order_block(Bg, Dg, Cg, Kg, n, m, LK, Z, S, Ls, Kc, y, Kb + 36 * g);
        if (!st && !second) {   /* K_e = K_b; the joint motion −x = K_θ⁻¹ Bᵀ y */
            memcpy(Ke + 36 * g, Kb + 36 * g, sizeof(double) * 36);
            gemm_nn(Z, y, mg, (int)m, (int)n, 6, 0);
        } else if (!st) {
            const double *Gg = (const double *)b[4].view.buf + g * m * m;
            st = second_order_block(Bg, Dg, Cg, Kg, Gg, (const double *)b[5].view.buf + g * m * 6,
                                    (const double *)b[6].view.buf + g * 36, n, m, LK, Z, BZ, S, Ls, y, rhs, mg,
                                    Ke + 36 * g);
        }
        status[g] = st;
    }
    Py_END_ALLOW_THREADS
    free(w);
    pg_release(b, 11);
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"stiffness", (PyCFunction)(void (*)(void))stiffness, METH_FASTCALL,
     "stiffness(nc, m, nv, geometric, J, A, W, rows, C, K, raw, gather, AdF, dJ, out) -> status (0: done)"},
    {"certified_positive_definite", (PyCFunction)pg_certified_positive_definite, METH_O,
     "certified_positive_definite(K) -> bool: finite, symmetric and certified positive definite"},
    {"solve_batch", (PyCFunction)(void (*)(void))solve_batch, METH_FASTCALL,
     "solve_batch(N, n, m, B, D, C, K, G, Wtx, Wxx, Kb, Ke, motion, status) -> None"},
    {"first_order", (PyCFunction)(void (*)(void))first_order, METH_FASTCALL,
     "first_order(B, D, C, K, scatter, nd, out) -> status (0: done)"},
    {"condition_numbers", (PyCFunction)(void (*)(void))pg_condition_numbers, METH_FASTCALL,
     "condition_numbers(J, gathers, shapes, out) -> None"},
    {"rigid_pose", (PyCFunction)(void (*)(void))pg_rigid_pose, METH_FASTCALL,
     "rigid_pose(M, bound) -> int (1: rigid to round-off, 2: numpy decides, 0: the general path)"},
    {"contact_inputs", (PyCFunction)(void (*)(void))pg_contact_inputs, METH_FASTCALL,
     "contact_inputs(contacts, ndarray, bounds, bound, normals, given, forces, Cs) -> int (-1: the general path)"},
    {"contact_frames", (PyCFunction)(void (*)(void))pg_contact_frames, METH_FASTCALL,
     "contact_frames(T_j, T_f, normals, given, R_B, p_B, bound, out) -> status (0: done)"},
    {"joint_jacobians", (PyCFunction)(void (*)(void))pg_joint_jacobians, METH_FASTCALL,
     "joint_jacobians(Jj, hessians, AdF, tv, column_major, J_out, raw_out) -> None"},
    {"check_numbers", (PyCFunction)(void (*)(void))pg_check_numbers, METH_FASTCALL,
     "check_numbers(W, J_B, points, p_B, J, gathers, shapes, values, lo, hi, out) -> None"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "kernel_c",
                                    "The compiled kernel of pingrasp (see pingrasp.kernel).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit_kernel_c(void) {
    PyObject *mod = PyModule_Create(&module);
    if (mod && (PyModule_AddIntConstant(mod, "MAX_CONTACTS", PG_MAX_CONTACTS) ||
                PyModule_AddIntConstant(mod, "MAX_JOINTS", PG_MAX_JOINTS))) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
