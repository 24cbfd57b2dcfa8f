/* pingrasp.kernel_c: the small dense linear algebra its source files share (row-major, m, n ≤ a few tens: plain
 * loops, which beat a BLAS call's overhead at these sizes). */
#ifndef PINGRASP_KERNEL_C_LINALG_H
#define PINGRASP_KERNEL_C_LINALG_H
#include "kernel_c.h"

/* Σ a_q b_q in four interleaved sums: a single running sum is one long chain of dependent additions, which
 * costs more than every other loop here (the compiler may not reorder floating-point sums itself). */
static inline double dot(const double *a, const double *b, long n) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    long q = 0;
    for (; q + 4 <= n; q += 4) {
        s0 += a[q] * b[q];
        s1 += a[q + 1] * b[q + 1];
        s2 += a[q + 2] * b[q + 2];
        s3 += a[q + 3] * b[q + 3];
    }
    for (; q < n; q++) s0 += a[q] * b[q];
    return (s0 + s1) + (s2 + s3);
}

/* Lower Cholesky factor of the symmetric n×n matrix A (its lower triangle is read), in place in L (may be A).
 * Returns 0, or k + 1 if the k-th pivot is not positive (LAPACK potrf's info; NaN fails too). */
static inline int cholesky(const double *A, double *L, int n) {
    for (int j = 0; j < n; j++) {
        double d = A[j * n + j] - dot(L + j * n, L + j * n, j);
        if (!(d > 0.0)) return j + 1;
        d = sqrt(d);
        L[j * n + j] = d;
        for (int i = j + 1; i < n; i++) {
            L[i * n + j] = (A[i * n + j] - dot(L + i * n, L + j * n, j)) / d;
        }
        for (int i = 0; i < j; i++) L[i * n + j] = 0.0;   /* the upper triangle zeroed (LAPACK's clean=1) */
    }
    return 0;
}

/* X ← (L Lᵀ)⁻¹ X for X (n × k), in place. */
static inline void cholesky_solve(const double *L, double *X, int n, int k) {
    for (int i = 0; i < n; i++) {
        double *restrict xi = X + (size_t)i * k;
        for (int p = 0; p < i; p++) {
            const double l = L[i * n + p], *restrict xp = X + (size_t)p * k;
            for (int c = 0; c < k; c++) xi[c] -= l * xp[c];
        }
        const double d = L[i * n + i];
        for (int c = 0; c < k; c++) xi[c] /= d;
    }
    for (int i = n - 1; i >= 0; i--) {
        double *restrict xi = X + (size_t)i * k;
        for (int p = i + 1; p < n; p++) {
            const double l = L[p * n + i], *restrict xp = X + (size_t)p * k;
            for (int c = 0; c < k; c++) xi[c] -= l * xp[c];
        }
        const double d = L[i * n + i];
        for (int c = 0; c < k; c++) xi[c] /= d;
    }
}

/* pingrasp.stiffness._pivots_positive: every squared pivot above 1e-11 × M's largest diagonal entry. */
static inline int pivots_positive(const double *L, const double *M, int n) {
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < n; i++) {
        if (L[i * n + i] < lo) lo = L[i * n + i];
        if (M[i * n + i] > hi) hi = M[i * n + i];
    }
    return n == 0 || lo * lo > 1e-11 * hi;
}

/* C (r × c) = Aᵀ B for A (k × r), B (k × c), added to C if add. */
static inline void gemm_tn(const double *restrict A, const double *restrict B, double *restrict C, int k, int r, int c,
                           int add) {
    if (!add) memset(C, 0, sizeof(double) * (size_t)r * c);
    for (int p = 0; p < k; p++)
        for (int i = 0; i < r; i++) {
            const double a = A[(size_t)p * r + i];
            if (a == 0.0) continue;   /* H's zero rows and D's zero blocks: skipped (0·inf gives no NaN here) */
            const double *b = B + (size_t)p * c;
            double *ci = C + (size_t)i * c;
            for (int j = 0; j < c; j++) ci[j] += a * b[j];
        }
}

/* C (r × c) = A B for A (r × k), B (k × c), added to C if add. */
static inline void gemm_nn(const double *restrict A, const double *restrict B, double *restrict C, int r, int k, int c,
                           int add) {
    if (!add) memset(C, 0, sizeof(double) * (size_t)r * c);
    for (int i = 0; i < r; i++) {
        double *ci = C + (size_t)i * c;
        for (int p = 0; p < k; p++) {
            const double a = A[(size_t)i * k + p];
            if (a == 0.0) continue;
            const double *b = B + (size_t)p * c;
            for (int j = 0; j < c; j++) ci[j] += a * b[j];
        }
    }
}

/* K ← ½ (K + Kᵀ) for a 6×6 K. */
static inline void symmetrise6(double *K) {
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < i; j++) {
            const double s = 0.5 * (K[i * 6 + j] + K[j * 6 + i]);
            K[i * 6 + j] = K[j * 6 + i] = s;
        }
}

#endif
