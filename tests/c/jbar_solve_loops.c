/*
 * The step's J-bar solve as generic loops over index tables: the code templates/c/source.c.jinja
 * printed for every block before the straight-line version (and still prints above
 * symgen.codegen.backends.c.solve.UNROLL_MAX_BLOCK), kept here as the reference of
 * tests/test_jbar_solve.py.  Written by hand from the documented rule, not generated.
 *
 * The including file defines: the type `real`, FABS (fabs or fabsf), ONE (1 as a literal of real),
 * K (block size), N (joints), NSEL (joint selections, N - K) and, when NSEL > 0, the tables
 * block_rows[K], block_joints[K], selection_rows[NSEL], selection_joints[NSEL], selection_inverse[NSEL].
 */

static void loops_gather_block(const real Jbar[N * N], real A[K * K]) {
#if NSEL > 0
    int i, j;
    for (i = 0; i < K; ++i) {
        for (j = 0; j < K; ++j) {
            A[i * K + j] = Jbar[block_rows[i] * N + block_joints[j]];
        }
    }
#else
    int i;
    for (i = 0; i < N * N; ++i) {
        A[i] = Jbar[i];
    }
#endif
}

/* PA = LU with partial pivoting (first row with the largest |A_ik|, strict >), 1 / U_kk in inv_diag;
 * 0 when a pivot is not above tol * max|A_ij|. */
static int loops_lu_factor(real A[K * K], int pivot[K], real inv_diag[K], real tol) {
    real scale = 0;
    int i, j, k;
    for (i = 0; i < K * K; ++i) {
        scale = FABS(A[i]) > scale ? FABS(A[i]) : scale;
    }
    for (k = 0; k < K; ++k) {
        int best = k;
        real big = FABS(A[k * K + k]), inv;
        for (i = k + 1; i < K; ++i) {
            real a = FABS(A[i * K + k]);
            best = a > big ? i : best;
            big = a > big ? a : big;
        }
        if (!(big > tol * scale)) {
            return 0;
        }
        pivot[k] = best;
        for (j = 0; j < K; ++j) {
            real t = A[k * K + j];
            A[k * K + j] = A[best * K + j];
            A[best * K + j] = t;
        }
        inv = ONE / A[k * K + k];
        inv_diag[k] = inv;
        for (i = k + 1; i < K; ++i) {
            real l = A[i * K + k] * inv;
            A[i * K + k] = l;
            for (j = k + 1; j < K; ++j) {
                A[i * K + j] -= l * A[k * K + j];
            }
        }
    }
    return 1;
}

static void loops_lu_solve(const real LU[K * K], const int pivot[K], const real inv_diag[K], real b[K]) {
    int i, j;
    for (i = 0; i < K; ++i) {
        real t = b[i];
        b[i] = b[pivot[i]];
        b[pivot[i]] = t;
    }
    for (i = 1; i < K; ++i) {
        real sum = b[i];
        for (j = 0; j < i; ++j) {
            sum -= LU[i * K + j] * b[j];
        }
        b[i] = sum;
    }
    for (i = K - 1; i >= 0; --i) {
        real sum = b[i];
        for (j = K - 1; j > i; --j) {   /* the unknown solved last (b[i + 1]) subtracted last */
            sum -= LU[i * K + j] * b[j];
        }
        b[i] = sum * inv_diag[i];
    }
}

static void loops_solve(const real LU[K * K], const int pivot[K], const real inv_diag[K], const real Jbar[N * N],
                        const real b[N], real x[N]) {
#if NSEL > 0
    real y[K];
    int i, j;
    for (j = 0; j < NSEL; ++j) {
        x[selection_joints[j]] = b[selection_rows[j]] * selection_inverse[j];
    }
    for (i = 0; i < K; ++i) {
        real sum = b[block_rows[i]];
        for (j = 0; j < NSEL; ++j) {
            sum -= Jbar[block_rows[i] * N + selection_joints[j]] * x[selection_joints[j]];
        }
        y[i] = sum;
    }
    loops_lu_solve(LU, pivot, inv_diag, y);
    for (i = 0; i < K; ++i) {
        x[block_joints[i]] = y[i];
    }
#else
    int i;
    (void)Jbar;
    for (i = 0; i < N; ++i) {
        x[i] = b[i];
    }
    loops_lu_solve(LU, pivot, inv_diag, x);
#endif
}

/* What the step does with the routines: gather, factorise, and (when not singular) solve. */
int loops_factor_solve(const real *Jbar, const real *b, real tol, real *LU, int *pivot, real *inv_diag, real *x) {
    loops_gather_block(Jbar, LU);
    if (!loops_lu_factor(LU, pivot, inv_diag, tol)) {
        return 0;
    }
    loops_solve(LU, pivot, inv_diag, Jbar, b, x);
    return 1;
}
