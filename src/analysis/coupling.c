/* Coupling metrics: overlap, gap (within Omega), violation and design deviation, both
 * slice-wise exact (2D booleans on sections, Gauss-Legendre between breakpoints) and on
 * a voxel grid (point membership at k^3 stratified points per cell, k = 1: the cell
 * centre; computed exactly per grid line). */
#include "an_internal.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

void mg_coupling_free(mg_coupling *c)
{
    if (!c)
        return;
    free(c->pairs);
    c->pairs = NULL;
    c->npairs = 0;
}

static void part_world_bbox(const mg_eval_part *p, mg_vec3 *lo, mg_vec3 *hi)
{
    *lo = (mg_vec3){INFINITY, INFINITY, INFINITY};
    *hi = (mg_vec3){-INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 8; k++) {
        mg_vec3 c = {(k & 1) ? p->hi.x : p->lo.x, (k & 2) ? p->hi.y : p->lo.y, (k & 4) ? p->hi.z : p->lo.z};
        mg_vec3 w = mg_xform_apply(&p->place, c);
        for (int a = 0; a < 3; a++) {
            mg_v3_set(lo, a, fmin(mg_v3_get(*lo, a), mg_v3_get(w, a)));
            mg_v3_set(hi, a, fmax(mg_v3_get(*hi, a), mg_v3_get(w, a)));
        }
    }
}

static mg_vec3 axis_vec(int k)
{
    mg_vec3 e = {0, 0, 0};
    mg_v3_set(&e, k, 1);
    return e;
}

/* ------------------------------------------------------------------ voxel pass */

typedef struct vox_ctx {
    const mg_eval *a, *d;
    size_t np, npairs;
    int L, I, J;        /* line axis and the two transverse axes */
    long n[3];
    double h;
    mg_vec3 lo;
    mg_ivals *design;   /* nlines * np: design intervals on the cell-centre lines */
    int k;              /* samples per cell and axis (k^2 sub-lines, k points along each) */
} vox_ctx;

static size_t pair_index(size_t a, size_t b, size_t np)
{
    /* a < b */
    return a * np - a * (a + 1) / 2 + (b - a - 1);
}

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
 * centres (iv_count_centres). */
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

typedef struct box3 { mg_vec3 lo, hi; } box3;

static void box_add(box3 *b, int axis, double v)
{
    mg_v3_set(&b->lo, axis, fmin(mg_v3_get(b->lo, axis), v));
    mg_v3_set(&b->hi, axis, fmax(mg_v3_get(b->hi, axis), v));
}

static void box_merge(box3 *b, const box3 *o)
{
    for (int k = 0; k < 3; k++) {
        box_add(b, k, mg_v3_get(o->lo, k));
        box_add(b, k, mg_v3_get(o->hi, k));
    }
}

static box3 box_empty(void)
{
    box3 b = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
    return b;
}

static bool box_is_empty(const box3 *b) { return b->lo.x > b->hi.x; }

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

static mg_status voxel_metrics(vox_ctx *v, const box3 *omega_pairs, mg_coupling *out, int64_t *pair_ov,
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
static mg_status voxel_design(vox_ctx *v, box3 *iface, mg_error *err)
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

/* ------------------------------------------------------------------ exact pass */

typedef struct slice_res {
    double overlap, gap, dev, bnd;
    double *pov, *pgap; /* per pair */
    mg_status st;
    mg_error err;
} slice_res;

static void plane_frame(int A, double w, mg_frame *f)
{
    int U = (A + 1) % 3, V = (A + 2) % 3;
    f->origin = mg_v3_scale(axis_vec(A), w);
    f->u = axis_vec(U);
    f->v = axis_vec(V);
    f->n = axis_vec(A);
}

static mg_status omega_rect(const box3 *b, int A, double w, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (box_is_empty(b) || w < mg_v3_get(b->lo, A) || w > mg_v3_get(b->hi, A))
        return MG_OK;
    int U = (A + 1) % 3, V = (A + 2) % 3;
    return mg_shape_rect(mg_v3_get(b->lo, U), mg_v3_get(b->lo, V), mg_v3_get(b->hi, U), mg_v3_get(b->hi, V), out, err);
}

static mg_status exact_slice(const mg_eval *a, const mg_eval *d, int A, double w,
                             const box3 *omega_pairs, size_t npairs, double ftol, slice_res *r)
{
    const size_t np = a->nparts;
    mg_frame P;
    plane_frame(A, w, &P);
    mg_error *err = &r->err;
    mg_shape *S = calloc(np, sizeof *S), *T = calloc(np, sizeof *T);
    mg_shape US = {0}, UT = {0}, OV = {0}, OM = {0}, tmp = {0}, tmp2 = {0};
    mg_status st = (S && T) ? MG_OK : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t i = 0; i < np && !st; i++) {
        st = mg_eval_part_section(&a->parts[i], &P, ftol, &S[i], err);
        if (!st)
            st = mg_eval_part_section(&d->parts[i], &P, ftol, &T[i], err);
        if (!st) {
            /* deviation: |S| + |T| - 2 |S n T| */
            st = an_bool(&S[i], &T[i], MG_BOOL_INTERSECTION, &tmp, err);
            if (!st)
                r->dev += fmax(0, mg_shape_area(&S[i]) + mg_shape_area(&T[i]) - 2 * mg_shape_area(&tmp));
            mg_shape_free(&tmp);
        }
        if (!st)
            st = an_bool_acc(&US, &S[i], MG_BOOL_UNION, err);
        if (!st)
            st = an_bool_acc(&UT, &T[i], MG_BOOL_UNION, err);
    }
    for (size_t x = 0; x < np && !st; x++)
        for (size_t y = x + 1; y < np && !st; y++) {
            size_t k = pair_index(x, y, np);
            st = an_bool(&S[x], &S[y], MG_BOOL_INTERSECTION, &tmp, err);
            if (!st) {
                r->pov[k] = mg_shape_area(&tmp);
                if (np > 2)
                    st = an_bool_acc(&OV, &tmp, MG_BOOL_UNION, err);
                else {
                    r->overlap = r->pov[k];
                    r->bnd += mg_shape_perimeter(&tmp);
                }
            }
            mg_shape_free(&tmp);
            if (st)
                break;
            mg_shape om;
            st = omega_rect(&omega_pairs[k], A, w, &om, err);
            if (!st && om.n > 0) {
                st = an_bool_acc(&OM, &om, MG_BOOL_UNION, err);
                /* pair gap */
                if (!st)
                    st = an_bool(&T[x], &T[y], MG_BOOL_UNION, &tmp, err);
                if (!st)
                    st = an_bool(&tmp, &om, MG_BOOL_INTERSECTION, &tmp2, err);
                mg_shape_free(&tmp);
                if (!st)
                    st = an_bool(&tmp2, &US, MG_BOOL_DIFFERENCE, &tmp, err);
                if (!st)
                    r->pgap[k] = mg_shape_area(&tmp);
                mg_shape_free(&tmp);
                mg_shape_free(&tmp2);
            }
            mg_shape_free(&om);
        }
    if (!st && np > 2) {
        r->overlap = mg_shape_area(&OV);
        r->bnd += mg_shape_perimeter(&OV);
    }
    if (!st && OM.n > 0) {
        st = an_bool(&UT, &OM, MG_BOOL_INTERSECTION, &tmp, err);
        if (!st)
            st = an_bool(&tmp, &US, MG_BOOL_DIFFERENCE, &tmp2, err);
        if (!st) {
            r->gap = mg_shape_area(&tmp2);
            r->bnd += mg_shape_perimeter(&tmp2);
        }
        mg_shape_free(&tmp);
        mg_shape_free(&tmp2);
    }
    (void)npairs;
    for (size_t i = 0; i < np; i++) {
        if (S)
            mg_shape_free(&S[i]);
        if (T)
            mg_shape_free(&T[i]);
    }
    free(S);
    free(T);
    mg_shape_free(&US);
    mg_shape_free(&UT);
    mg_shape_free(&OV);
    mg_shape_free(&OM);
    r->st = st;
    return st;
}

typedef struct bpts {
    double *v;
    size_t n, cap;
} bpts;

static void bp_add(bpts *b, double x)
{
    if (!isfinite(x))
        return;
    if (b->n == b->cap) {
        size_t nc = b->cap ? 2 * b->cap : 64;
        double *nv = realloc(b->v, nc * sizeof *nv);
        if (!nv)
            return; /* fewer breakpoints only cost accuracy */
        b->v = nv;
        b->cap = nc;
    }
    b->v[b->n++] = x;
}

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

/* classification of a prism relative to axis A: 0 parallel, 1 perpendicular, 2 oblique */
static int prism_kind(const mg_eval_part *p, const mg_prism *pr, int A)
{
    mg_vec3 n = mg_xform_rotate(&p->place, pr->frame.n);
    double c = fabs(mg_v3_get(n, A));
    if (c >= 1 - 1e-12)
        return 0;
    if (c <= 1e-12)
        return 1;
    return 2;
}

static bool shape_has_arc(const mg_shape *s)
{
    for (size_t l = 0; l < s->n; l++)
        for (size_t i = 0; i < s->loops[l].n; i++)
            if (s->loops[l].v[i].bulge != 0)
                return true;
    return false;
}

/* whether the arc passes the direction ang (radians) from its centre */
static bool arc_has_angle(const mg_arc *arc, double ang)
{
    double rel = arc->sweep >= 0 ? ang - arc->a0 : arc->a0 - ang;
    rel = fmod(rel, 2 * MG_PI);
    if (rel < 0)
        rel += 2 * MG_PI;
    return rel <= fabs(arc->sweep);
}

static void prism_breakpoints(const mg_eval_part *p, const mg_prism *pr, int A, bpts *b)
{
    mg_vec3 o = mg_xform_apply(&p->place, pr->frame.origin);
    mg_vec3 u = mg_xform_rotate(&p->place, pr->frame.u), v = mg_xform_rotate(&p->place, pr->frame.v);
    mg_vec3 n = mg_xform_rotate(&p->place, pr->frame.n);
    int kind = prism_kind(p, pr, A);
    double oA = mg_v3_get(o, A), uA = mg_v3_get(u, A), vA = mg_v3_get(v, A), nA = mg_v3_get(n, A);
    if (kind == 0) {
        bp_add(b, oA + pr->zlo * nA);
        bp_add(b, oA + pr->zhi * nA);
        return;
    }
    double zs[2] = {pr->zlo, isfinite(pr->zhi) ? pr->zhi : pr->zlo};
    for (size_t l = 0; l < pr->shape.n; l++) {
        const mg_loop *lp = &pr->shape.loops[l];
        for (size_t i = 0; i < lp->n; i++) {
            mg_vertex a = lp->v[i];
            for (int z = 0; z < (kind == 2 ? 2 : 1); z++)
                bp_add(b, oA + a.x * uA + a.y * vA + zs[z] * nA);
            mg_arc arc;
            if (a.bulge != 0 && mg_seg_arc(a, lp->v[(i + 1) % lp->n], &arc)) {
                double phi = atan2(vA, uA);
                for (int k = 0; k < 2; k++) {
                    double ang = phi + k * MG_PI;
                    if (arc_has_angle(&arc, ang)) {
                        double x = arc.c.x + arc.r * cos(ang), y = arc.c.y + arc.r * sin(ang);
                        for (int z = 0; z < (kind == 2 ? 2 : 1); z++)
                            bp_add(b, oA + x * uA + y * vA + zs[z] * nA);
                    }
                }
            }
        }
    }
}

/* Topology events of a perpendicular prism P (normal in the slice plane): its sections
 * are rectangles whose edges s = s_k(w) move with w. The area is not smooth where such an
 * edge passes a fixed vertex, an extreme point of a fixed arc, or the crossing of P's
 * floor with a fixed boundary (fixed = the sections of prisms parallel to the slices).
 * For each such value c of the coordinate along the edges' normal dh, the w at which
 * P's profile boundary reaches c is an event. */
typedef struct wprism { const mg_eval_part *p; const mg_prism *pr; int kind; } wprism;

static void world_frame(const wprism *q, mg_vec3 *o, mg_vec3 *u, mg_vec3 *v, mg_vec3 *n)
{
    mg_frame w = mg_frame_xform(&q->p->place, &q->pr->frame);
    *o = w.origin;
    *u = w.u;
    *v = w.v;
    *n = w.n;
}

static void perp_events(const wprism *P, const wprism *all, size_t nall, int A, bpts *b)
{
    mg_vec3 o, u, v, n;
    world_frame(P, &o, &u, &v, &n);
    double gx = mg_v3_get(u, A), gy = mg_v3_get(v, A);
    double gl = hypot(gx, gy);
    if (!(gl > 0.5))
        return;
    gx /= gl;
    gy /= gl;
    mg_vec3 dh = mg_v3_add(mg_v3_scale(u, -gy), mg_v3_scale(v, gx));
    double odh = mg_v3_dot(o, dh), oA = mg_v3_get(o, A);
    mg_ivals iv = {0};
    bpts cs = {0};
    for (size_t k = 0; k < nall; k++) {
        const wprism *Q = &all[k];
        if (Q->kind != 0)
            continue;
        mg_vec3 qo, qu, qv, qn;
        world_frame(Q, &qo, &qu, &qv, &qn);
        double hu = mg_v3_dot(qu, dh), hv = mg_v3_dot(qv, dh), h0 = mg_v3_dot(qo, dh);
        for (size_t l = 0; l < Q->pr->shape.n; l++) {
            const mg_loop *lp = &Q->pr->shape.loops[l];
            for (size_t i = 0; i < lp->n; i++) {
                mg_vertex a = lp->v[i];
                bp_add(&cs, h0 + a.x * hu + a.y * hv);
                mg_arc arc;
                if (a.bulge != 0 && mg_seg_arc(a, lp->v[(i + 1) % lp->n], &arc)) {
                    double phi = atan2(hv, hu);
                    for (int e = 0; e < 2; e++) {
                        double ang = phi + e * MG_PI;
                        if (arc_has_angle(&arc, ang))
                            bp_add(&cs, h0 + (arc.c.x + arc.r * cos(ang)) * hu + (arc.c.y + arc.r * sin(ang)) * hv);
                    }
                }
            }
        }
        /* P's floor plane (o + zlo n) crossing Q's profile boundary: the line
         * (qo + X qu + Y qv - o) . n = zlo in Q's profile plane */
        double nu = mg_v3_dot(qu, n), nv = mg_v3_dot(qv, n), n0 = mg_v3_dot(mg_v3_sub(qo, o), n);
        double nl = hypot(nu, nv);
        double zl[2] = {P->pr->zlo, P->pr->zhi};
        for (int z = 0; z < 2 && nl > 1e-12; z++) {
            if (!isfinite(zl[z]))
                continue;
            double off = (zl[z] - n0) / nl;
            mg_vec2 p0 = {nu / nl * off, nv / nl * off}, d = {-nv / nl, nu / nl};
            if (mg_shape_line(&Q->pr->shape, p0, d, &iv, NULL) != MG_OK)
                continue;
            for (size_t m = 0; m < 2 * iv.n; m++) {
                double X = p0.x + iv.t[m] * d.x, Y = p0.y + iv.t[m] * d.y;
                bp_add(&cs, h0 + X * hu + Y * hv);
            }
        }
    }
    /* every c: where does P's profile boundary reach the line (X, Y) . h = c - odh? */
    for (size_t k = 0; k < cs.n; k++) {
        double sc = cs.v[k] - odh;
        mg_vec2 p0 = {-gy * sc, gx * sc}, d = {gx, gy};
        if (mg_shape_line(&P->pr->shape, p0, d, &iv, NULL) != MG_OK)
            continue;
        for (size_t m = 0; m < 2 * iv.n; m++)
            bp_add(b, oA + iv.t[m]);
    }
    free(cs.v);
    mg_ivals_free(&iv);
}

static int choose_axis(const mg_eval *a)
{
    int count[3] = {0, 0, 0};
    for (size_t i = 0; i < a->nparts; i++) {
        const mg_eval_part *p = &a->parts[i];
        for (size_t c = 0; c <= p->ncuts; c++) {
            const mg_prism *pr = c < p->ncuts ? &p->cuts[c] : &p->stock;
            mg_vec3 n = mg_xform_rotate(&p->place, pr->frame.n);
            for (int k = 0; k < 3; k++)
                if (fabs(mg_v3_get(n, k)) >= 1 - 1e-12)
                    count[k] += c < p->ncuts ? 2 : 1;
        }
    }
    int best = 2;
    for (int k = 0; k < 3; k++)
        if (count[k] > count[best])
            best = k;
    return best;
}

/* Position and weight of Gauss node x (weight gw on [-1, 1]) in [a, b]. For curved
 * sections (mode 2) the areas have square-root end point singularities (a line leaving
 * an arc tangentially): the smoothstep substitution w = a + (b - a)(3u^2 - 2u^3) makes
 * the integrand smooth at both ends. */
static double slice_pos(double a, double b, double x, double gw, int mode, double *wt)
{
    double u = 0.5 * (1 + x);
    if (mode == 2) {
        if (wt)
            *wt = 0.5 * gw * (b - a) * 6 * u * (1 - u);
        return a + (b - a) * u * u * (3 - 2 * u);
    }
    if (wt)
        *wt = 0.5 * gw * (b - a);
    return a + (b - a) * u;
}

static mg_status exact_metrics(const mg_eval *a, const mg_eval *d, const mg_coupling_opts *o,
                               int A, const box3 *omega_pairs, size_t npairs, double wlo, double whi,
                               mg_coupling *out, mg_error *err)
{
    bpts b = {0};
    bp_add(&b, wlo);
    bp_add(&b, whi);
    int mode = 0; /* 0: all sections constant between breakpoints, 1: polynomial, 2: curved */
    bool oblique = false;
    const mg_eval *js[2] = {a, d};
    for (int q = 0; q < 2; q++)
        for (size_t i = 0; i < js[q]->nparts; i++) {
            const mg_eval_part *p = &js[q]->parts[i];
            mg_vec3 lo, hi;
            part_world_bbox(p, &lo, &hi);
            bp_add(&b, mg_v3_get(lo, A));
            bp_add(&b, mg_v3_get(hi, A));
            for (size_t c = 0; c <= p->ncuts; c++) {
                const mg_prism *pr = c < p->ncuts ? &p->cuts[c] : &p->stock;
                prism_breakpoints(p, pr, A, &b);
                int k = prism_kind(p, pr, A);
                int m = k == 0 ? 0 : ((k == 1 && !shape_has_arc(&pr->shape)) ? 1 : 2);
                if (k == 2)
                    oblique = true;
                if (m > mode)
                    mode = m;
            }
        }
    {
        size_t nall = 0;
        for (int q = 0; q < 2; q++)
            for (size_t i = 0; i < js[q]->nparts; i++)
                nall += js[q]->parts[i].ncuts + 1;
        wprism *all = calloc(nall ? nall : 1, sizeof *all);
        if (all) {
            size_t m = 0;
            for (int q = 0; q < 2; q++)
                for (size_t i = 0; i < js[q]->nparts; i++) {
                    const mg_eval_part *p = &js[q]->parts[i];
                    for (size_t c = 0; c <= p->ncuts; c++) {
                        const mg_prism *pr = c < p->ncuts ? &p->cuts[c] : &p->stock;
                        all[m++] = (wprism){p, pr, prism_kind(p, pr, A)};
                    }
                }
            for (size_t k = 0; k < nall; k++)
                if (all[k].kind == 1)
                    perp_events(&all[k], all, nall, A, &b);
            free(all);
        }
    }
    for (size_t k = 0; k < npairs; k++)
        if (!box_is_empty(&omega_pairs[k])) {
            bp_add(&b, mg_v3_get(omega_pairs[k].lo, A));
            bp_add(&b, mg_v3_get(omega_pairs[k].hi, A));
        }
    qsort(b.v, b.n, sizeof *b.v, cmpd);
    /* clip to [wlo, whi], dedupe */
    double ext = whi - wlo;
    double tol = 1e-9 * (1 + fabs(wlo) + fabs(whi));
    double maxstep = o->max_step > 0 ? o->max_step : ext / 32;
    int ng = o->gauss > 0 ? o->gauss : (mode == 0 ? 1 : (mode == 1 || oblique ? 3 : 5));
    if (ng > 12)
        ng = 12;
    double gx[12], gw[12];
    an_gauss(ng, gx, gw);
    /* intervals */
    size_t nint = 0, capint = 0;
    double *iv = NULL;
    double prev = NAN;
    for (size_t k = 0; k < b.n; k++) {
        double x = b.v[k];
        if (x < wlo || x > whi)
            continue;
        if (!isnan(prev) && x - prev > tol) {
            int sub = 1;
            if (mode == 2 && x - prev > maxstep)
                sub = (int)ceil((x - prev) / maxstep);
            for (int s = 0; s < sub; s++) {
                if (nint == capint) {
                    capint = capint ? 2 * capint : 64;
                    double *ni = realloc(iv, 2 * capint * sizeof *ni);
                    if (!ni) {
                        free(iv);
                        free(b.v);
                        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                    }
                    iv = ni;
                }
                iv[2 * nint] = prev + (x - prev) * s / sub;
                iv[2 * nint + 1] = prev + (x - prev) * (s + 1) / sub;
                nint++;
            }
        }
        if (isnan(prev) || x - prev > tol)
            prev = x;
    }
    free(b.v);
    size_t ns = nint * (size_t)ng;
    slice_res *res = calloc(ns ? ns : 1, sizeof *res);
    double *pbuf = calloc(2 * (ns ? ns : 1) * (npairs ? npairs : 1), sizeof *pbuf);
    if (!res || !pbuf) {
        free(res);
        free(pbuf);
        free(iv);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    for (size_t s = 0; s < ns; s++) {
        res[s].pov = pbuf + 2 * s * (npairs ? npairs : 1);
        res[s].pgap = res[s].pov + (npairs ? npairs : 1);
    }
#pragma omp parallel for schedule(dynamic, 1)
    for (long s = 0; s < (long)ns; s++) {
        size_t k = (size_t)s / (size_t)ng, g = (size_t)s % (size_t)ng;
        double w = slice_pos(iv[2 * k], iv[2 * k + 1], gx[g], gw[g], mode, NULL);
        exact_slice(a, d, A, w, omega_pairs, npairs, o->flatten_tol > 0 ? o->flatten_tol : 1e-3, &res[s]);
    }
    mg_status st = MG_OK;
    for (size_t s = 0; s < ns; s++) {
        if (res[s].st) {
            st = res[s].st;
            if (err)
                *err = res[s].err;
            break;
        }
        size_t k = s / (size_t)ng, g = s % (size_t)ng;
        double wt;
        (void)slice_pos(iv[2 * k], iv[2 * k + 1], gx[g], gw[g], mode, &wt);
        out->overlap += wt * res[s].overlap;
        out->gap += wt * res[s].gap;
        out->deviation += wt * res[s].dev;
        out->violation_area += wt * res[s].bnd;
        for (size_t p = 0; p < npairs; p++) {
            out->pairs[p].overlap += wt * res[s].pov[p];
            out->pairs[p].gap += wt * res[s].pgap[p];
        }
    }
    out->slices = ns;
    free(res);
    free(pbuf);
    free(iv);
    return st;
}

/* ------------------------------------------------------------------ driver */

mg_status mg_coupling_compute(const mg_eval *a, const mg_eval *design,
                              const mg_coupling_opts *opt, mg_coupling *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    mg_coupling_opts o = {0};
    if (opt)
        o = *opt;
    if (!(o.tau > 0))
        o.tau = MG_TAU_DEFAULT;
    if (o.voxels <= 0)
        o.voxels = MG_VOXELS_DEFAULT;
    if (o.voxel_samples <= 0)
        o.voxel_samples = MG_VOXEL_SAMPLES_DEFAULT;
    if (o.voxel_samples > 8)
        o.voxel_samples = 8;
    if (a->nparts != design->nparts)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "the model and the design differ in parts (%zu vs %zu)",
                       a->nparts, design->nparts);
    const size_t np = a->nparts;
    out->tau = o.tau;
    size_t npairs = np * (np - (np > 0)) / 2;
    out->pairs = calloc(npairs ? npairs : 1, sizeof *out->pairs);
    box3 *iface = calloc(npairs ? npairs : 1, sizeof *iface);
    box3 *omega = calloc(npairs ? npairs : 1, sizeof *omega);
    int64_t *pov = calloc(npairs + 1, sizeof *pov), *pgap = calloc(npairs + 1, sizeof *pgap);
    if (!out->pairs || !iface || !omega || !pov || !pgap) {
        free(iface);
        free(omega);
        free(pov);
        free(pgap);
        mg_coupling_free(out);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    out->npairs = npairs;
    for (size_t x = 0, k = 0; x < np; x++)
        for (size_t y = x + 1; y < np; y++, k++) {
            out->pairs[k].a = x;
            out->pairs[k].b = y;
            iface[k] = box_empty();
        }
    /* grid over the union of the stock boxes (model and design) */
    box3 all = box_empty();
    for (size_t i = 0; i < np; i++) {
        box3 b;
        part_world_bbox(&a->parts[i], &b.lo, &b.hi);
        box_merge(&all, &b);
        part_world_bbox(&design->parts[i], &b.lo, &b.hi);
        box_merge(&all, &b);
    }
    mg_status st = MG_OK;
    size_t nlines = 0;
    vox_ctx v = {0};
    v.a = a;
    v.d = design;
    v.np = np;
    v.npairs = npairs;
    v.k = o.voxel_samples;
    out->voxel_samples = v.k;
    if (np == 0 || box_is_empty(&all)) {
        st = MG_OK;
        goto done;
    }
    double emin = INFINITY, emax = 0;
    for (int k = 0; k < 3; k++) {
        double e = mg_v3_get(all.hi, k) - mg_v3_get(all.lo, k);
        if (e > 0)
            emin = fmin(emin, e);
        if (e > emax) {
            emax = e;
            v.L = k;
        }
    }
    if (!isfinite(emin)) {
        st = mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "the joint has no volume");
        goto done;
    }
    /* cell: the thinnest stock extent over the parts / N (30 / 256 for the paper's 30 mm
     * stock), coarsened if needed so that the grid has at most 4 N^2 lines */
    double smin = INFINITY;
    for (size_t i = 0; i < np; i++) {
        const mg_eval_part *p = &a->parts[i];
        for (int k = 0; k < 3; k++) {
            double e = mg_v3_get(p->hi, k) - mg_v3_get(p->lo, k);
            if (e > 0)
                smin = fmin(smin, e);
        }
    }
    if (!isfinite(smin))
        smin = emin;
    v.h = smin / o.voxels;
    {
        double e1 = 0, e2 = 0; /* the two extents across the lines */
        for (int k = 0; k < 3; k++) {
            if (k == v.L)
                continue;
            double e = mg_v3_get(all.hi, k) - mg_v3_get(all.lo, k);
            if (e1 == 0)
                e1 = e;
            else
                e2 = e;
        }
        double maxlines = 4.0 * o.voxels * o.voxels;
        if ((e1 / v.h) * (e2 / v.h) > maxlines)
            v.h = sqrt(e1 * e2 / maxlines);
    }
    v.lo = all.lo;
    for (int k = 0; k < 3; k++) {
        double e = mg_v3_get(all.hi, k) - mg_v3_get(all.lo, k);
        v.n[k] = (long)ceil(e / v.h - 1e-9);
        if (v.n[k] < 1)
            v.n[k] = 1;
        out->grid[k] = (int)v.n[k];
    }
    v.I = (v.L + 1) % 3;
    v.J = (v.L + 2) % 3;
    out->voxel_cell = v.h;
    nlines = (size_t)(v.n[v.I] * v.n[v.J]);
    v.design = calloc(nlines * np, sizeof *v.design);
    if (!v.design) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel grid)");
        goto done;
    }
    st = voxel_design(&v, iface, err);
    if (st)
        goto done;
    double margin = o.margin > 0 ? o.margin : 2 * a->radius + v.h;
    if (!(margin >= 0))
        margin = v.h;
    box3 om_all = box_empty();
    for (size_t k = 0; k < npairs; k++) {
        omega[k] = iface[k];
        if (!box_is_empty(&iface[k])) {
            out->pairs[k].mating = true;
            omega[k].lo = mg_v3_sub(omega[k].lo, (mg_vec3){margin, margin, margin});
            omega[k].hi = mg_v3_add(omega[k].hi, (mg_vec3){margin, margin, margin});
            box_merge(&om_all, &omega[k]);
        }
        out->pairs[k].omega_lo = omega[k].lo;
        out->pairs[k].omega_hi = omega[k].hi;
    }
    out->omega_lo = om_all.lo;
    out->omega_hi = om_all.hi;
    int64_t tot[3] = {0, 0, 0};
    st = voxel_metrics(&v, omega, out, pov, pgap, tot, err);
    if (st)
        goto done;
    double cell = v.h * v.h * v.h / ((double)v.k * v.k * v.k); /* volume of one sample */
    int64_t ovsum = 0;
    for (size_t k = 0; k < npairs; k++) {
        out->pairs[k].voxel_overlap = (double)pov[k] * cell;
        out->pairs[k].voxel_gap = (double)pgap[k] * cell;
        ovsum += pov[k];
    }
    out->voxel_overlap = (double)(np > 2 ? tot[0] : ovsum) * cell;
    out->voxel_gap = (double)tot[1] * cell;
    out->voxel_deviation = (double)tot[2] * cell;
    out->voxel_violation = out->voxel_overlap + out->voxel_gap;
    if (!o.skip_exact) {
        int A = o.axis >= 1 && o.axis <= 3 ? o.axis - 1 : choose_axis(a);
        out->axis = A;
        st = exact_metrics(a, design, &o, A, omega, npairs, mg_v3_get(all.lo, A), mg_v3_get(all.hi, A), out, err);
        if (st)
            goto done;
        out->violation = out->overlap + out->gap;
        out->coupled = out->violation < o.tau;
    } else {
        out->axis = -1;
        out->overlap = out->voxel_overlap;
        out->gap = out->voxel_gap;
        out->deviation = out->voxel_deviation;
        out->violation = out->voxel_violation;
        for (size_t k = 0; k < npairs; k++) {
            out->pairs[k].overlap = out->pairs[k].voxel_overlap;
            out->pairs[k].gap = out->pairs[k].voxel_gap;
        }
        out->coupled = out->voxel_violation < o.tau;
    }
done:
    if (v.design) {
        for (size_t k = 0; k < nlines * np; k++)
            mg_ivals_free(&v.design[k]);
        free(v.design);
    }
    free(iface);
    free(omega);
    free(pov);
    free(pgap);
    if (st)
        mg_coupling_free(out);
    return st;
}
