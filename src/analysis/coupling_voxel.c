/* Coupling metrics, voxel pass: point membership at k^3 stratified points per cell (k = 1:
 * the cell centre), computed exactly per grid line from the evaluator's line intervals. */
#include "coupling.h"

#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif




static mg_vec3 line_origin(const vox_ctx *v, long i, long j)
{
    mg_vec3 p = {0, 0, 0};
    mg_v3_set(&p, v->I, mg_v3_get(v->lo, v->I) + ((double)i + 0.5) * v->h);
    mg_v3_set(&p, v->J, mg_v3_get(v->lo, v->J) + ((double)j + 0.5) * v->h);
    return p;
}

/* Sample pattern of a cell: sub-line s = a k + b (a, b < k) crosses the cell at the
 * multi-jittered offsets ((a k + b + 0.5) / k^2, (b k + a + 0.5) / k^2) of a cell (k x k
 * strata, and k^2 distinct offsets along each transverse axis, so that a wall parallel to
 * the grid meets k^2 phases); along the line it samples k points per cell at
 * (m + (t + 0.5) / k^2) h / k, t = ((a + b) mod k) k + a, so that the k^3 points of a cell
 * take k^3 distinct positions along every axis. k = 1: the cell centre. */
static void sub_offsets(int k, int s, double *oi, double *oj, double *ol)
{
    int a = s / k, b = s % k, n = k * k;
    *oi = ((double)(a * k + b) + 0.5) / n;
    *oj = ((double)(b * k + a) + 0.5) / n;
    *ol = ((double)(((a + b) % k) * k + a) + 0.5) / n;
}

static mg_vec3 sub_origin(const vox_ctx *v, long i, long j, double oi, double oj)
{
    mg_vec3 p = {0, 0, 0};
    mg_v3_set(&p, v->I, mg_v3_get(v->lo, v->I) + ((double)i + oi) * v->h);
    mg_v3_set(&p, v->J, mg_v3_get(v->lo, v->J) + ((double)j + oj) * v->h);
    return p;
}

/* Number of the points lo + (m + phase) step, m = 0..n-1, inside the intervals. Points
 * within 1e-6 steps of an end point are left out: boundary points are ambiguous, and the
 * same face computed from two shapes (a profile and its opening, or two mating parts)
 * must not be decided two ways when the lattice hits it. phase 0.5, step h: the cell
 * centres. */
static int64_t count_points(const mg_ivals *s, double lo, double step, double phase, long n)
{
    const double eps = 1e-6;
    int64_t c = 0;
    for (size_t i = 0; i < s->n; i++) {
        double a = (s->t[2 * i] - lo) / step - phase + eps, b = (s->t[2 * i + 1] - lo) / step - phase - eps;
        if (!(b >= a))
            continue;
        if (b < 0 || a > (double)(n - 1))
            continue;
        long k0 = a <= 0 ? 0 : (long)ceil(a);
        long k1 = b >= (double)(n - 1) ? n - 1 : (long)floor(b);
        if (k1 >= k0)
            c += k1 - k0 + 1;
    }
    return c;
}

/* contact between intervals of part a on line 1 and of part b on line 2 */
static void contacts(const vox_ctx *v, const mg_ivals *A, const mg_ivals *B, bool same_line,
                     double ci, double cj, box3 *bx)
{
    double tol = 1e-6 + 1e-9 * v->h * (double)v->n[v->L];
    for (size_t x = 0; x < A->n; x++)
        for (size_t y = 0; y < B->n; y++) {
            double a0 = A->t[2 * x], a1 = A->t[2 * x + 1], b0 = B->t[2 * y], b1 = B->t[2 * y + 1];
            double lo, hi;
            if (same_line) {
                if (fabs(a1 - b0) <= tol)
                    lo = hi = 0.5 * (a1 + b0);
                else if (fabs(b1 - a0) <= tol)
                    lo = hi = 0.5 * (b1 + a0);
                else if (fmin(a1, b1) - fmax(a0, b0) > tol) { /* overlapping parts */
                    lo = fmax(a0, b0);
                    hi = fmin(a1, b1);
                } else
                    continue;
            } else {
                lo = fmax(a0, b0);
                hi = fmin(a1, b1);
                if (!(hi >= lo))
                    continue;
            }
            box_add(bx, v->L, lo);
            box_add(bx, v->L, hi);
            box_add(bx, v->I, ci);
            box_add(bx, v->J, cj);
        }
}

static mg_status line_parts(const mg_eval *a, mg_vec3 p, mg_vec3 d, double tmin, double tmax,
                            mg_ivals *out, mg_eval_scratch *sc, mg_error *err)
{
    for (size_t i = 0; i < a->nparts; i++) {
        const mg_eval_part *pt = &a->parts[i];
        mg_vec3 q = mg_xform_apply(&pt->inv, p), dl = mg_xform_rotate(&pt->inv, d);
        mg_status st = mg_eval_part_line_local(pt, q, dl, tmin, tmax, &out[i], sc, err);
        if (st)
            return st;
    }
    return MG_OK;
}

mg_status an_voxel_metrics(vox_ctx *v, const box3 *omega_pairs, mg_coupling *out, int64_t *pair_ov,
                           int64_t *pair_gap, int64_t *tot, mg_error *err)
{
    const long ni = v->n[v->I], nj = v->n[v->J];
    const long nl = ni * nj;
    const size_t np = v->np, npairs = v->npairs;
    const int k = v->k, nsub = v->k * v->k;
    const double step = v->h / k, llo = mg_v3_get(v->lo, v->L);
    const long npts = v->n[v->L] * k;
    mg_vec3 d = axis_vec(v->L);
    double tmin = mg_v3_get(v->lo, v->L) - v->h, tmax = tmin + v->h * (double)(v->n[v->L] + 2);
    mg_status gst = MG_OK;
    mg_error gerr;
    memset(&gerr, 0, sizeof gerr);
    long gline = -1;
    (void)out;
#pragma omp parallel
    {
        mg_ivals *S = calloc(np, sizeof *S);
        mg_ivals *Tsub = k > 1 ? calloc(np, sizeof *Tsub) : NULL; /* design on a sub-line */
        mg_ivals w[8];
        memset(w, 0, sizeof w);
        mg_eval_scratch sc = {0};
        int64_t *lov = calloc(npairs + 1, sizeof *lov), *lgap = calloc(npairs + 1, sizeof *lgap);
        int64_t ltot[3] = {0, 0, 0}; /* overlap, gap, deviation */
        mg_error lerr;
        memset(&lerr, 0, sizeof lerr);
        mg_status lst = (S && lov && lgap && (k == 1 || Tsub)) ? MG_OK : MG_ERR_NOMEM;
        long lline = -1;
#pragma omp for schedule(dynamic, 16)
        for (long li = 0; li < nl; li++) {
            if (lst)
                continue;
            long i = li / nj, j = li % nj;
            mg_status st = MG_OK;
            for (int sub = 0; sub < nsub && !st; sub++) {
                double oi, oj, ph;
                sub_offsets(k, sub, &oi, &oj, &ph);
                mg_vec3 p = sub_origin(v, i, j, oi, oj);
                st = line_parts(v->a, p, d, tmin, tmax, S, &sc, &lerr);
                const mg_ivals *T = &v->design[(size_t)li * np];
                if (!st && k > 1) {
                    st = line_parts(v->d, p, d, tmin, tmax, Tsub, &sc, &lerr);
                    T = Tsub;
                }
                /* overlaps */
                for (size_t x = 0; x < np && !st; x++)
                    for (size_t y = x + 1; y < np && !st; y++) {
                        st = mg_ivals_combine(&S[x], &S[y], MG_IV_INTER, &w[3], &lerr);
                        lov[pair_index(x, y, np)] += count_points(&w[3], llo, step, ph, npts);
                    }
                const mg_ivals *sp[64];
                size_t nsp = np < 64 ? np : 64;
                for (size_t x = 0; x < nsp; x++)
                    sp[x] = &S[x];
                if (!st && np > 2)
                    st = mg_ivals_atleast2(sp, nsp, &w[3], &lerr);
                if (!st && np > 2)
                    ltot[0] += count_points(&w[3], llo, step, ph, npts);
                /* unions */
                mg_ivals_clear(&w[4]); /* US */
                mg_ivals_clear(&w[5]); /* UT */
                for (size_t x = 0; x < np && !st; x++) {
                    st = mg_ivals_combine(&w[4], &S[x], MG_IV_UNION, &w[3], &lerr);
                    if (!st)
                        st = mg_ivals_copy(&w[3], &w[4], &lerr);
                    if (!st)
                        st = mg_ivals_combine(&w[5], &T[x], MG_IV_UNION, &w[3], &lerr);
                    if (!st)
                        st = mg_ivals_copy(&w[3], &w[5], &lerr);
                    if (!st)
                        st = mg_ivals_combine(&S[x], &T[x], MG_IV_XOR, &w[3], &lerr);
                    if (!st)
                        ltot[2] += count_points(&w[3], llo, step, ph, npts);
                }
                /* Omega on this line and gaps */
                double ci = mg_v3_get(p, v->I), cj = mg_v3_get(p, v->J);
                mg_ivals_clear(&w[6]);
                for (size_t x = 0; x < np && !st; x++)
                    for (size_t y = x + 1; y < np && !st; y++) {
                        const box3 *b = &omega_pairs[pair_index(x, y, np)];
                        if (box_is_empty(b) || ci < mg_v3_get(b->lo, v->I) || ci > mg_v3_get(b->hi, v->I) ||
                            cj < mg_v3_get(b->lo, v->J) || cj > mg_v3_get(b->hi, v->J))
                            continue;
                        mg_ivals om = {0};
                        st = mg_ivals_push(&om, mg_v3_get(b->lo, v->L), mg_v3_get(b->hi, v->L), &lerr);
                        if (!st)
                            st = mg_ivals_combine(&w[6], &om, MG_IV_UNION, &w[3], &lerr);
                        if (!st)
                            st = mg_ivals_copy(&w[3], &w[6], &lerr);
                        /* pair gap: ((T_x u T_y) n Omega_xy) - US */
                        if (!st)
                            st = mg_ivals_combine(&T[x], &T[y], MG_IV_UNION, &w[3], &lerr);
                        if (!st)
                            st = mg_ivals_combine(&w[3], &om, MG_IV_INTER, &w[7], &lerr);
                        if (!st)
                            st = mg_ivals_combine(&w[7], &w[4], MG_IV_DIFF, &w[3], &lerr);
                        if (!st)
                            lgap[pair_index(x, y, np)] += count_points(&w[3], llo, step, ph, npts);
                        mg_ivals_free(&om);
                    }
                if (!st && w[6].n > 0) {
                    st = mg_ivals_combine(&w[5], &w[6], MG_IV_INTER, &w[7], &lerr);
                    if (!st)
                        st = mg_ivals_combine(&w[7], &w[4], MG_IV_DIFF, &w[3], &lerr);
                    if (!st)
                        ltot[1] += count_points(&w[3], llo, step, ph, npts);
                }
            }
            if (st) {
                lst = st;
                lline = li;
            }
        }
#pragma omp critical(mg_an_voxel_merge)
        {
            if (lst && (gst == MG_OK || lline < gline)) {
                gst = lst;
                gline = lline;
                gerr = lerr;
            }
            if (lov && lgap)
                for (size_t q = 0; q < npairs; q++) {
                    pair_ov[q] += lov[q];
                    pair_gap[q] += lgap[q];
                }
            for (int q = 0; q < 3; q++)
                tot[q] += ltot[q];
        }
        if (S)
            for (size_t x = 0; x < np; x++)
                mg_ivals_free(&S[x]);
        free(S);
        if (Tsub)
            for (size_t x = 0; x < np; x++)
                mg_ivals_free(&Tsub[x]);
        free(Tsub);
        for (int q = 0; q < 8; q++)
            mg_ivals_free(&w[q]);
        mg_eval_scratch_free(&sc);
        free(lov);
        free(lgap);
    }
    if (gst) {
        if (err)
            *err = gerr;
        if (gst == MG_ERR_NOMEM && err && !err->msg[0])
            mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel metrics)");
    }
    return gst;
}

/* Design intervals of every line and the interface boxes of every pair. */
mg_status an_voxel_design(vox_ctx *v, box3 *iface, mg_error *err)
{
    const long ni = v->n[v->I], nj = v->n[v->J];
    const long nl = ni * nj;
    const size_t np = v->np;
    mg_vec3 d = axis_vec(v->L);
    double tmin = mg_v3_get(v->lo, v->L) - v->h, tmax = tmin + v->h * (double)(v->n[v->L] + 2);
    mg_status gst = MG_OK;
    mg_error gerr;
    memset(&gerr, 0, sizeof gerr);
#pragma omp parallel
    {
        mg_eval_scratch sc = {0};
        mg_error lerr;
        memset(&lerr, 0, sizeof lerr);
        mg_status lst = MG_OK;
#pragma omp for schedule(dynamic, 64)
        for (long li = 0; li < nl; li++) {
            if (lst)
                continue;
            long i = li / nj, j = li % nj;
            mg_vec3 p = line_origin(v, i, j);
            lst = line_parts(v->d, p, d, tmin, tmax, &v->design[(size_t)li * np], &sc, &lerr);
        }
#pragma omp critical(mg_an_voxel_design)
        {
            if (lst && gst == MG_OK) {
                gst = lst;
                gerr = lerr;
            }
        }
        mg_eval_scratch_free(&sc);
    }
    if (gst) {
        if (err)
            *err = gerr;
        return gst;
    }
    /* interfaces: sequential, deterministic */
    for (long i = 0; i < ni; i++)
        for (long j = 0; j < nj; j++) {
            const mg_ivals *T = &v->design[(size_t)(i * nj + j) * np];
            mg_vec3 p = line_origin(v, i, j);
            double ci = mg_v3_get(p, v->I), cj = mg_v3_get(p, v->J);
            for (size_t x = 0; x < np; x++)
                for (size_t y = x + 1; y < np; y++) {
                    box3 *b = &iface[pair_index(x, y, np)];
                    contacts(v, &T[x], &T[y], true, ci, cj, b);
                    if (i + 1 < ni) {
                        const mg_ivals *U = &v->design[(size_t)((i + 1) * nj + j) * np];
                        contacts(v, &T[x], &U[y], false, ci + 0.5 * v->h, cj, b);
                        contacts(v, &U[x], &T[y], false, ci + 0.5 * v->h, cj, b);
                    }
                    if (j + 1 < nj) {
                        const mg_ivals *U = &v->design[(size_t)(i * nj + j + 1) * np];
                        contacts(v, &T[x], &U[y], false, ci, cj + 0.5 * v->h, b);
                        contacts(v, &U[x], &T[y], false, ci, cj + 0.5 * v->h, b);
                    }
                }
        }
    return MG_OK;
}
