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
static int64_t count_one(double a0, double b0, double lo, double step, double phase, long n)
{
    const double eps = 1e-6;
    double a = (a0 - lo) / step - phase + eps, b = (b0 - lo) / step - phase - eps;
    if (!(b >= a))
        return 0;
    if (b < 0 || a > (double)(n - 1))
        return 0;
    long k0 = a <= 0 ? 0 : (long)ceil(a);
    long k1 = b >= (double)(n - 1) ? n - 1 : (long)floor(b);
    return k1 >= k0 ? k1 - k0 + 1 : 0;
}

static int64_t count_points(const mg_ivals *s, double lo, double step, double phase, long n)
{
    int64_t c = 0;
    for (size_t i = 0; i < s->n; i++)
        c += count_one(s->t[2 * i], s->t[2 * i + 1], lo, step, phase, n);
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

/* The counts of one sub-line: cnt[0, npairs) overlaps per pair, [npairs, 2 npairs) gaps
 * per pair, then points in >= 2 parts, the gap and the design deviation. */
static mg_status line_counts(const vox_ctx *v, const box3 *omega_pairs, const mg_ivals *S, const mg_ivals *T,
                             double ci, double cj, double ph, int64_t *cnt, mg_ivals w[8], mg_error *err)
{
    const size_t np = v->np, npairs = v->npairs;
    const double step = v->h / v->k, llo = mg_v3_get(v->lo, v->L);
    const long npts = v->n[v->L] * v->k;
    int64_t *lov = cnt, *lgap = cnt + npairs, *ltot = cnt + 2 * npairs;
    mg_status st = MG_OK;
    /* overlaps */
    for (size_t x = 0; x < np && !st; x++)
        for (size_t y = x + 1; y < np && !st; y++) {
            st = mg_ivals_combine(&S[x], &S[y], MG_IV_INTER, &w[3], err);
            lov[pair_index(x, y, np)] += count_points(&w[3], llo, step, ph, npts);
        }
    const mg_ivals *sp[64];
    size_t nsp = np < 64 ? np : 64;
    for (size_t x = 0; x < nsp; x++)
        sp[x] = &S[x];
    if (!st && np > 2)
        st = mg_ivals_atleast2(sp, nsp, &w[3], err);
    if (!st && np > 2)
        ltot[0] += count_points(&w[3], llo, step, ph, npts);
    /* unions */
    mg_ivals_clear(&w[4]); /* US */
    mg_ivals_clear(&w[5]); /* UT */
    for (size_t x = 0; x < np && !st; x++) {
        st = mg_ivals_combine(&w[4], &S[x], MG_IV_UNION, &w[3], err);
        if (!st)
            st = mg_ivals_copy(&w[3], &w[4], err);
        if (!st)
            st = mg_ivals_combine(&w[5], &T[x], MG_IV_UNION, &w[3], err);
        if (!st)
            st = mg_ivals_copy(&w[3], &w[5], err);
        if (!st)
            st = mg_ivals_combine(&S[x], &T[x], MG_IV_XOR, &w[3], err);
        if (!st)
            ltot[2] += count_points(&w[3], llo, step, ph, npts);
    }
    /* Omega on this line and gaps */
    mg_ivals_clear(&w[6]);
    for (size_t x = 0; x < np && !st; x++)
        for (size_t y = x + 1; y < np && !st; y++) {
            const box3 *b = &omega_pairs[pair_index(x, y, np)];
            if (box_is_empty(b) || ci < mg_v3_get(b->lo, v->I) || ci > mg_v3_get(b->hi, v->I) ||
                cj < mg_v3_get(b->lo, v->J) || cj > mg_v3_get(b->hi, v->J))
                continue;
            mg_ivals_clear(&w[2]);
            st = mg_ivals_push(&w[2], mg_v3_get(b->lo, v->L), mg_v3_get(b->hi, v->L), err);
            if (!st)
                st = mg_ivals_combine(&w[6], &w[2], MG_IV_UNION, &w[3], err);
            if (!st)
                st = mg_ivals_copy(&w[3], &w[6], err);
            /* pair gap: ((T_x u T_y) n Omega_xy) - US */
            if (!st)
                st = mg_ivals_combine(&T[x], &T[y], MG_IV_UNION, &w[3], err);
            if (!st)
                st = mg_ivals_combine(&w[3], &w[2], MG_IV_INTER, &w[7], err);
            if (!st)
                st = mg_ivals_combine(&w[7], &w[4], MG_IV_DIFF, &w[3], err);
            if (!st)
                lgap[pair_index(x, y, np)] += count_points(&w[3], llo, step, ph, npts);
        }
    if (!st && w[6].n > 0) {
        st = mg_ivals_combine(&w[5], &w[6], MG_IV_INTER, &w[7], err);
        if (!st)
            st = mg_ivals_combine(&w[7], &w[4], MG_IV_DIFF, &w[3], err);
        if (!st)
            ltot[1] += count_points(&w[3], llo, step, ph, npts);
    }
    return st;
}

/* The same counts in one sweep over the end points of every prism's intervals (model
 * parts 0..np-1, design parts np..2np-1, then the Omega boxes): every set line_counts
 * forms by pairwise combinations is, as mg_ivals_combine makes it, the closure of the
 * open pieces between consecutive distinct end points where a predicate of the parts'
 * memberships holds, merged into maximal runs; the sweep evaluates the predicates on
 * every piece and counts each maximal run as count_points does. Bits of the predicate
 * mask: [0, npairs) overlap of a pair, [npairs, 2 npairs) gap of a pair, 2 npairs: in
 * >= 2 parts (np > 2), 2 npairs + 1: the gap, then one deviation bit per part. */
static size_t sweep_bits(size_t np, size_t npairs) { return 2 * npairs + 2 + np; }

static uint64_t predicates(size_t np, size_t npairs, uint64_t S, uint64_t T, uint64_t om)
{
    uint64_t f = 0;
    bool US = S != 0;
    for (size_t x = 0, q = 0; x < np; x++)
        for (size_t y = x + 1; y < np; y++, q++) {
            if ((S >> x) & (S >> y) & 1)
                f |= (uint64_t)1 << q;
            if (!US && ((om >> q) & 1) && (((T >> x) | (T >> y)) & 1))
                f |= (uint64_t)1 << (npairs + q);
        }
    if (np > 2 && (S & (S - 1)))
        f |= (uint64_t)1 << (2 * npairs);
    if (T && om && !US)
        f |= (uint64_t)1 << (2 * npairs + 1);
    return f | ((S ^ T) << (2 * npairs + 2));
}

static mg_status sweep_counts(const vox_ctx *v, an_events *ev, int *depth, double ph, int64_t *cnt, mg_error *err)
{
    const size_t np = v->np, npairs = v->npairs;
    const double step = v->h / v->k, llo = mg_v3_get(v->lo, v->L);
    const long npts = v->n[v->L] * v->k;
    mg_status st = an_events_sort(ev, err);
    if (st)
        return st;
    /* depth: stock and cut cover counts of the 2 np parts, then the Omega boxes */
    int *sd = depth, *cd = depth + 2 * np, *od = depth + 4 * np;
    memset(depth, 0, (4 * np + npairs) * sizeof *depth);
    uint64_t S = 0, T = 0, om = 0, fm = 0;
    double start[64];
    const an_event *e = ev->e;
    for (size_t i = 0; i < ev->n;) {
        double t = e[i].t;
        for (; i < ev->n && e[i].t == t; i++) {
            uint32_t p = e[i].part;
            if (e[i].stock == 2) {
                od[p] += e[i].delta;
                om = od[p] > 0 ? om | ((uint64_t)1 << p) : om & ~((uint64_t)1 << p);
                continue;
            }
            if (e[i].stock)
                sd[p] += e[i].delta;
            else
                cd[p] += e[i].delta;
            bool in = sd[p] > 0 && cd[p] == 0;
            uint64_t *m = p < np ? &S : &T;
            uint64_t b = (uint64_t)1 << (p < np ? p : p - np);
            *m = in ? *m | b : *m & ~b;
        }
        uint64_t nf = predicates(np, npairs, S, T, om), ch = nf ^ fm;
        while (ch) {
            int b = __builtin_ctzll(ch);
            ch &= ch - 1;
            if ((nf >> b) & 1) {
                start[b] = t;
                continue;
            }
            size_t slot = (size_t)b < 2 * npairs + 2 ? (size_t)b : 2 * npairs + 2;
            cnt[slot] += count_one(start[b], t, llo, step, ph, npts);
        }
        fm = nf;
    }
    return MG_OK;
}

/* Omega of the line: one run per pair whose box holds the line (as line_counts). */
static mg_status omega_events(const vox_ctx *v, const box3 *omega_pairs, double ci, double cj, an_events *ev,
                              mg_error *err)
{
    for (size_t q = 0; q < v->npairs; q++) {
        const box3 *b = &omega_pairs[q];
        if (box_is_empty(b) || ci < mg_v3_get(b->lo, v->I) || ci > mg_v3_get(b->hi, v->I) ||
            cj < mg_v3_get(b->lo, v->J) || cj > mg_v3_get(b->hi, v->J))
            continue;
        double lo = mg_v3_get(b->lo, v->L), hi = mg_v3_get(b->hi, v->L);
        if (!(hi >= lo))
            continue;
        mg_ivals one = {(double[2]){lo, hi}, 1, 1};
        mg_status st = an_events_add(ev, &one, (uint32_t)q, 0, 0, 0, err);
        if (st)
            return st;
        ev->e[ev->n - 2].stock = ev->e[ev->n - 1].stock = 2;
    }
    return MG_OK;
}

/* ---- counts of lines with equal prism lists, per thread */

typedef struct memo {
    size_t K, F, cap, n, mask;
    uint32_t *keys;
    int64_t *vals;
    uint32_t *slot; /* entry + 1; 0: free */
} memo;

/* Memory of the threads' tables together, at most (a full table only costs misses). */
#define VOX_MEMO_BYTES ((size_t)96 << 20)
/* and of their tables of rows (a row per cell row and sub-line offset: a few thousand) */
#define VOX_ROW_MEMO_BYTES ((size_t)4 << 20)

static void memo_init(memo *m, size_t K, size_t F, size_t bytes)
{
    size_t nthreads = 1;
#ifdef _OPENMP
    nthreads = (size_t)omp_get_num_threads();
#endif
    memset(m, 0, sizeof *m);
    m->K = K;
    m->F = F;
    size_t per = K * sizeof *m->keys + F * sizeof *m->vals + 2 * sizeof *m->slot;
    size_t cap = bytes / nthreads / per, nslot = 1024;
    while (2 * nslot <= 2 * cap && nslot < ((size_t)1 << 30))
        nslot *= 2;
    cap = nslot / 2;
    m->keys = malloc(cap * K * sizeof *m->keys);
    m->vals = malloc(cap * F * sizeof *m->vals);
    m->slot = calloc(nslot, sizeof *m->slot);
    if (!m->keys || !m->vals || !m->slot) { /* no table: every line is computed */
        free(m->keys);
        free(m->vals);
        free(m->slot);
        memset(m, 0, sizeof *m);
        return;
    }
    m->cap = cap;
    m->mask = nslot - 1;
}

static void memo_free(memo *m)
{
    free(m->keys);
    free(m->vals);
    free(m->slot);
    memset(m, 0, sizeof *m);
}

static size_t memo_hash(const uint32_t *k, size_t K)
{
    uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (size_t i = 0; i < K; i++) {
        h = (h ^ k[i]) * 0xff51afd7ed558ccdULL;
        h ^= h >> 32;
    }
    return (size_t)h;
}

/* The slot of key: its entry's or the free one where it goes. */
static uint32_t *memo_slot(const memo *m, const uint32_t *key)
{
    size_t s = memo_hash(key, m->K) & m->mask;
    for (;;) {
        uint32_t e = m->slot[s];
        if (e == 0 || memcmp(&m->keys[(size_t)(e - 1) * m->K], key, m->K * sizeof *key) == 0)
            return &m->slot[s];
        s = (s + 1) & m->mask;
    }
}

static void memo_put(memo *m, uint32_t *slot, const uint32_t *key, const int64_t *vals)
{
    if (m->n >= m->cap)
        return;
    memcpy(&m->keys[m->n * m->K], key, m->K * sizeof *key);
    memcpy(&m->vals[m->n * m->F], vals, m->F * sizeof *vals);
    *slot = (uint32_t)(++m->n);
}

/* ---- the pass */

typedef struct vox_thread {
    mg_ivals *S, *T, w[8];
    mg_eval_scratch sc;
    an_grid_scratch ga, gd;
    uint32_t *key;
    int64_t *cnt, *acc; /* this line's counts; the thread's sums */
    memo m;
    uint32_t *sig;      /* a row's signature (the memo key of rows) */
    int64_t *row;       /* a row's counts */
    memo rows;
    an_events ev;
    int *depth;
} vox_thread;

static mg_status thread_init(vox_thread *t, const vox_ctx *v, const an_grid *ga, const an_grid *gd,
                             mg_error *err)
{
    memset(t, 0, sizeof *t);
    size_t F = 2 * v->npairs + 3;
    t->S = calloc(v->np ? v->np : 1, sizeof *t->S);
    t->T = calloc(v->np ? v->np : 1, sizeof *t->T);
    t->cnt = calloc(F, sizeof *t->cnt);
    t->acc = calloc(F, sizeof *t->acc);
    t->row = calloc(F, sizeof *t->row);
    t->depth = calloc(4 * v->np + v->npairs + 1, sizeof *t->depth);
    if (!t->S || !t->T || !t->cnt || !t->acc || !t->row || !t->depth)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel metrics)");
    if (!ga)
        return MG_OK;
    size_t K = 3 + an_grid_nprism(ga) + an_grid_nprism(gd);
    t->key = calloc(K, sizeof *t->key);
    if (!t->key)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel metrics)");
    mg_status st = an_grid_scratch_init(ga, &t->ga, err);
    if (!st)
        st = an_grid_scratch_init(gd, &t->gd, err);
    if (!st && v->npairs <= 64)
        memo_init(&t->m, K, F, VOX_MEMO_BYTES);
    if (!st && v->npairs <= 64 && (t->sig = calloc(K, sizeof *t->sig)))
        memo_init(&t->rows, K, F, VOX_ROW_MEMO_BYTES); /* no table: every row is computed */
    return st;
}

static void thread_free(vox_thread *t, size_t np)
{
    for (size_t x = 0; t->S && x < np; x++)
        mg_ivals_free(&t->S[x]);
    for (size_t x = 0; t->T && x < np; x++)
        mg_ivals_free(&t->T[x]);
    free(t->S);
    free(t->T);
    for (int q = 0; q < 8; q++)
        mg_ivals_free(&t->w[q]);
    mg_eval_scratch_free(&t->sc);
    an_grid_scratch_free(&t->ga);
    an_grid_scratch_free(&t->gd);
    free(t->key);
    free(t->cnt);
    free(t->acc);
    memo_free(&t->m);
    free(t->sig);
    free(t->row);
    memo_free(&t->rows);
    an_events_free(&t->ev);
    free(t->depth);
}

/* Reference path: every prism of every part queried on the line. */
static mg_status sub_line_queried(const vox_ctx *v, const box3 *omega, long li, int sub, vox_thread *t,
                                  mg_error *err)
{
    const long nj = v->n[v->J];
    long i = li / nj, j = li % nj;
    const int k = v->k;
    mg_vec3 d = axis_vec(v->L);
    double tmin = mg_v3_get(v->lo, v->L) - v->h, tmax = tmin + v->h * (double)(v->n[v->L] + 2);
    double oi, oj, ph;
    sub_offsets(k, sub, &oi, &oj, &ph);
    mg_vec3 p = sub_origin(v, i, j, oi, oj);
    mg_status st = line_parts(v->a, p, d, tmin, tmax, t->S, &t->sc, err);
    const mg_ivals *T = &v->design[(size_t)li * v->np];
    if (!st && k > 1) {
        st = line_parts(v->d, p, d, tmin, tmax, t->T, &t->sc, err);
        T = t->T;
    }
    memset(t->cnt, 0, (2 * v->npairs + 3) * sizeof *t->cnt);
    if (!st)
        st = line_counts(v, omega, t->S, T, mg_v3_get(p, v->I), mg_v3_get(p, v->J), ph, t->cnt, t->w, err);
    return st;
}

/* Table path: the prisms' lists from the grid tables; lines whose lists and Omega are
 * those of a line seen before (same sub-line offsets) take its counts. */
static mg_status sub_line_tabled(const vox_ctx *v, const an_grid *ga, const an_grid *gd, const box3 *omega,
                                 long li, int sub, vox_thread *t, mg_error *err)
{
    const long nj = v->n[v->J];
    long i = li / nj, j = li % nj;
    const int k = v->k, nsub = k * k;
    int a = sub / k, b = sub % k;
    long fI = i * nsub + a * k + b, fJ = j * nsub + b * k + a;
    double oi, oj, ph;
    sub_offsets(k, sub, &oi, &oj, &ph);
    mg_vec3 p = sub_origin(v, i, j, oi, oj);
    double ci = mg_v3_get(p, v->I), cj = mg_v3_get(p, v->J);
    size_t na = an_grid_nprism(ga), F = 2 * v->npairs + 3;
    bool ka, kd;
    mg_status st = an_grid_line(ga, fI, fJ, &t->ga, t->key + 3, &ka, err);
    if (!st)
        st = an_grid_line(gd, fI, fJ, &t->gd, t->key + 3 + na, &kd, err);
    if (st)
        return st;
    uint32_t *slot = NULL;
    if (ka && kd && t->m.cap) {
        uint64_t om = 0;
        for (size_t q = 0; q < v->npairs; q++) {
            const box3 *bx = &omega[q];
            if (!(box_is_empty(bx) || ci < mg_v3_get(bx->lo, v->I) || ci > mg_v3_get(bx->hi, v->I) ||
                  cj < mg_v3_get(bx->lo, v->J) || cj > mg_v3_get(bx->hi, v->J)))
                om |= (uint64_t)1 << q;
        }
        t->key[0] = (uint32_t)sub;
        t->key[1] = (uint32_t)om;
        t->key[2] = (uint32_t)(om >> 32);
        slot = memo_slot(&t->m, t->key);
        if (*slot) {
            memcpy(t->cnt, &t->m.vals[(size_t)(*slot - 1) * F], F * sizeof *t->cnt);
            return MG_OK;
        }
    }
    memset(t->cnt, 0, F * sizeof *t->cnt);
    if (sweep_bits(v->np, v->npairs) <= 64) {
        t->ev.n = t->ev.nrun = 0;
        st = an_grid_events(ga, &t->ga, 0, &t->ev, err);
        if (!st)
            st = an_grid_events(gd, &t->gd, (uint32_t)v->np, &t->ev, err);
        if (!st)
            st = omega_events(v, omega, ci, cj, &t->ev, err);
        if (!st)
            st = sweep_counts(v, &t->ev, t->depth, ph, t->cnt, err);
    } else {
        for (size_t x = 0; x < v->np && !st; x++) {
            st = an_grid_part(ga, x, &t->ga, &t->S[x], err);
            if (!st)
                st = an_grid_part(gd, x, &t->gd, &t->T[x], err);
        }
        if (!st)
            st = line_counts(v, omega, t->S, t->T, ci, cj, ph, t->cnt, t->w, err);
    }
    if (!st && slot)
        memo_put(&t->m, slot, t->key, t->cnt);
    return st;
}

/* The key of a row of sub-lines (cell row i, offset sub, every j) where both grids have
 * row signatures: the offset, the pairs whose Omega box holds the row's I
 * coordinate and the prisms' row signatures (an_grid_row_sig). Every line of the row has
 * lists, Omega and sample offsets that are functions of this key and j, so rows with
 * equal keys have equal counts. */
static bool row_key(const vox_ctx *v, const an_grid *ga, const an_grid *gd, const box3 *omega, long i, int sub,
                    uint32_t *key)
{
    const int k = v->k;
    int a = sub / k, b = sub % k;
    long fI = i * k * k + a * k + b;
    double oi, oj, ph;
    sub_offsets(k, sub, &oi, &oj, &ph);
    double ci = mg_v3_get(sub_origin(v, i, 0, oi, oj), v->I);
    uint64_t om = 0;
    for (size_t q = 0; q < v->npairs; q++) {
        const box3 *bx = &omega[q];
        if (!(box_is_empty(bx) || ci < mg_v3_get(bx->lo, v->I) || ci > mg_v3_get(bx->hi, v->I)))
            om |= (uint64_t)1 << q;
    }
    key[0] = (uint32_t)sub;
    key[1] = (uint32_t)om;
    key[2] = (uint32_t)(om >> 32);
    return an_grid_row_sig(ga, fI, key + 3) && an_grid_row_sig(gd, fI, key + 3 + an_grid_nprism(ga));
}

/* The counts of cell row i, every sub-line, into t->acc: rows seen before (same key)
 * take their counts; *bad gets the first line that failed. */
static mg_status row_counts(const vox_ctx *v, const an_grid *ga, const an_grid *gd, const box3 *omega, long i,
                            vox_thread *t, long *bad, mg_error *err)
{
    const long nj = v->n[v->J];
    const size_t F = 2 * v->npairs + 3;
    for (int sub = 0; sub < v->k * v->k; sub++) {
        uint32_t *slot = NULL;
        if (t->rows.cap && row_key(v, ga, gd, omega, i, sub, t->sig)) {
            slot = memo_slot(&t->rows, t->sig);
            if (*slot) {
                const int64_t *r = &t->rows.vals[(size_t)(*slot - 1) * F];
                for (size_t q = 0; q < F; q++)
                    t->acc[q] += r[q];
                continue;
            }
        }
        memset(t->row, 0, F * sizeof *t->row);
        for (long j = 0; j < nj; j++) {
            mg_status st = sub_line_tabled(v, ga, gd, omega, i * nj + j, sub, t, err);
            if (st) {
                *bad = i * nj + j;
                return st;
            }
            for (size_t q = 0; q < F; q++)
                t->row[q] += t->cnt[q];
        }
        for (size_t q = 0; q < F; q++)
            t->acc[q] += t->row[q];
        if (slot)
            memo_put(&t->rows, slot, t->sig, t->row);
    }
    return MG_OK;
}

mg_status an_voxel_metrics(vox_ctx *v, const box3 *omega_pairs, mg_coupling *out, int64_t *pair_ov,
                           int64_t *pair_gap, int64_t *tot, mg_error *err)
{
    const long nl = v->n[v->I] * v->n[v->J];
    const size_t npairs = v->npairs;
    const int nsub = v->k * v->k;
    an_grid *ga = NULL, *gd = NULL;
    mg_status gst = MG_OK;
    if (!v->per_line) {
        gst = an_grid_build(v, v->a, v->k, &ga, err);
        if (!gst)
            gst = an_grid_build(v, v->d, v->k, &gd, err);
        if (gst) {
            an_grid_free(ga);
            return gst;
        }
    }
    mg_error gerr;
    memset(&gerr, 0, sizeof gerr);
    long gline = -1;
    (void)out;
    /* rows as a whole where every prism is a side or axial prism */
    const bool by_rows = ga && an_grid_rows(ga) && an_grid_rows(gd);
#pragma omp parallel
    {
        vox_thread t;
        mg_error lerr;
        memset(&lerr, 0, sizeof lerr);
        mg_status lst = thread_init(&t, v, ga, gd, &lerr);
        long lline = -1;
        if (by_rows) {
#pragma omp for schedule(dynamic, 1)
            for (long i = 0; i < v->n[v->I]; i++)
                if (!lst)
                    lst = row_counts(v, ga, gd, omega_pairs, i, &t, &lline, &lerr);
        } else {
#pragma omp for schedule(dynamic, 16)
        for (long li = 0; li < nl; li++) {
            if (lst)
                continue;
            mg_status st = MG_OK;
            for (int sub = 0; sub < nsub && !st; sub++) {
                st = ga ? sub_line_tabled(v, ga, gd, omega_pairs, li, sub, &t, &lerr)
                        : sub_line_queried(v, omega_pairs, li, sub, &t, &lerr);
                for (size_t q = 0; q < 2 * npairs + 3 && !st; q++)
                    t.acc[q] += t.cnt[q];
            }
            if (st) {
                lst = st;
                lline = li;
            }
        }
        }
#pragma omp critical(mg_an_voxel_merge)
        {
            if (lst && (gst == MG_OK || lline < gline)) {
                gst = lst;
                gline = lline;
                gerr = lerr;
            }
            for (size_t q = 0; t.acc && q < npairs; q++) {
                pair_ov[q] += t.acc[q];
                pair_gap[q] += t.acc[npairs + q];
            }
            for (int q = 0; t.acc && q < 3; q++)
                tot[q] += t.acc[2 * npairs + (size_t)q];
        }
        thread_free(&t, v->np);
    }
    an_grid_free(ga);
    an_grid_free(gd);
    if (gst) {
        if (err)
            *err = gerr;
        if (gst == MG_ERR_NOMEM && err && !err->msg[0])
            mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel metrics)");
    }
    return gst;
}

/* Contacts of line (i, j) with itself and its next neighbour along J (Uj, or NULL) into
 * iface, with its next neighbour along I (Ui, or NULL) into inext. */
static void line_contacts(const vox_ctx *v, const mg_ivals *T, const mg_ivals *Ui, const mg_ivals *Uj, long i,
                          long j, box3 *iface, box3 *inext)
{
    const size_t np = v->np;
    mg_vec3 p = line_origin(v, i, j);
    double ci = mg_v3_get(p, v->I), cj = mg_v3_get(p, v->J);
    for (size_t x = 0; x < np; x++)
        for (size_t y = x + 1; y < np; y++) {
            box3 *b = &iface[pair_index(x, y, np)];
            contacts(v, &T[x], &T[y], true, ci, cj, b);
            if (Ui) {
                box3 *bn = &inext[pair_index(x, y, np)];
                contacts(v, &T[x], &Ui[y], false, ci + 0.5 * v->h, cj, bn);
                contacts(v, &Ui[x], &T[y], false, ci + 0.5 * v->h, cj, bn);
            }
            if (Uj) {
                contacts(v, &T[x], &Uj[y], false, ci, cj + 0.5 * v->h, b);
                contacts(v, &Uj[x], &T[y], false, ci, cj + 0.5 * v->h, b);
            }
        }
}

/* Design intervals of row i (all j) from the tables; a line whose prism lists are those
 * of the line before copies its intervals. */
static mg_status design_row(const vox_ctx *v, const an_grid *g, long i, an_grid_scratch *gs, uint32_t *key[2],
                            mg_ivals *row, mg_error *err)
{
    const long nj = v->n[v->J];
    const size_t np = v->np, K = an_grid_nprism(g);
    for (long j = 0; j < nj; j++) {
        bool keyed;
        uint32_t *kc = key[j & 1], *kp = key[(j & 1) ^ 1];
        mg_status st = an_grid_line(g, i, j, gs, kc, &keyed, err);
        if (st)
            return st;
        mg_ivals *T = &row[(size_t)j * np];
        if (j > 0 && keyed && kp[K] && memcmp(kc, kp, K * sizeof *kc) == 0) {
            for (size_t x = 0; x < np && !st; x++)
                st = mg_ivals_copy(&T[(long)x - (long)np], &T[x], err);
        } else {
            for (size_t x = 0; x < np && !st; x++)
                st = an_grid_part(g, x, gs, &T[x], err);
        }
        kc[K] = keyed;
        if (st)
            return st;
    }
    return MG_OK;
}

/* Row signatures of the design grid (k = 1: line value i is row i): K entries per row,
 * and whether the row has one. */
static mg_status design_sigs(const vox_ctx *v, const an_grid *g, uint32_t **sig, bool **ok, mg_error *err)
{
    const long ni = v->n[v->I];
    const size_t K = an_grid_nprism(g);
    *sig = calloc((size_t)ni * (K ? K : 1), sizeof **sig);
    *ok = calloc((size_t)ni, sizeof **ok);
    if (!*sig || !*ok)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel metrics)");
    const bool rows = an_grid_rows(g);
    for (long i = 0; i < ni && rows; i++)
        (*ok)[i] = an_grid_row_sig(g, i, *sig + (size_t)i * K);
    return MG_OK;
}

static bool same_rows(const uint32_t *sig, const bool *ok, size_t K, long a, long b)
{
    return ok[a] && ok[b] && memcmp(sig + (size_t)a * K, sig + (size_t)b * K, K * sizeof *sig) == 0;
}

/* Row i's contacts into rb (within the row) and rn (with row i + 1): from the intervals,
 * or, when rows i - 1, i and i + 1 have one signature (the same intervals as functions of
 * j), row i - 1's boxes at row i's I coordinate (the other coordinates are the same
 * values; a box is the min and max of its points, so that is what the points give). */
static void row_contacts(const vox_ctx *v, mg_ivals *cur, mg_ivals *nxt, long i, bool again, box3 *rb, box3 *rn)
{
    const long nj = v->n[v->J];
    const size_t np = v->np;
    if (again) {
        double ci = mg_v3_get(line_origin(v, i, 0), v->I), cn = ci + 0.5 * v->h;
        for (size_t q = 0; q < v->npairs; q++) {
            if (!box_is_empty(&rb[q]))
                mg_v3_set(&rb[q].lo, v->I, ci), mg_v3_set(&rb[q].hi, v->I, ci);
            if (!box_is_empty(&rn[q]))
                mg_v3_set(&rn[q].lo, v->I, cn), mg_v3_set(&rn[q].hi, v->I, cn);
        }
        return;
    }
    for (size_t q = 0; q < v->npairs; q++)
        rb[q] = rn[q] = box_empty();
    for (long j = 0; j < nj; j++)
        line_contacts(v, &cur[(size_t)j * np], nxt ? &nxt[(size_t)j * np] : NULL,
                      j + 1 < nj ? &cur[(size_t)(j + 1) * np] : NULL, i, j, rb, rn);
}

/* The interface boxes from the tables, row by row (two rows of intervals held); a row
 * with the signature of the row before shares its intervals. */
static mg_status design_tabled(vox_ctx *v, box3 *iface, mg_error *err)
{
    const long ni = v->n[v->I], nj = v->n[v->J];
    const size_t np = v->np, npairs = v->npairs;
    an_grid *g = NULL;
    mg_status st = an_grid_build(v, v->d, 1, &g, err);
    if (st)
        return st;
    size_t K = an_grid_nprism(g);
    an_grid_scratch gs;
    mg_ivals *rows = calloc(2 * (size_t)nj * (np ? np : 1), sizeof *rows);
    uint32_t *key[2] = {calloc(K + 1, sizeof(uint32_t)), calloc(K + 1, sizeof(uint32_t))};
    box3 *rb = calloc(2 * (npairs ? npairs : 1), sizeof *rb), *rn = rb ? rb + (npairs ? npairs : 1) : NULL;
    uint32_t *sig = NULL;
    bool *ok = NULL;
    st = an_grid_scratch_init(g, &gs, err);
    if (!st && (!rows || !key[0] || !key[1] || !rb))
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel metrics)");
    if (!st)
        st = design_sigs(v, g, &sig, &ok, err);
    mg_ivals *buf[2] = {rows, rows ? rows + (size_t)nj * np : NULL};
    mg_ivals *cur = buf[0];
    if (!st)
        st = design_row(v, g, 0, &gs, key, cur, err);
    for (long i = 0; i < ni && !st; i++) {
        mg_ivals *nxt = NULL;
        if (i + 1 < ni && same_rows(sig, ok, K, i, i + 1))
            nxt = cur;
        else if (i + 1 < ni) {
            nxt = cur == buf[0] ? buf[1] : buf[0];
            st = design_row(v, g, i + 1, &gs, key, nxt, err);
        }
        bool again = i > 0 && i + 1 < ni && same_rows(sig, ok, K, i - 1, i) && same_rows(sig, ok, K, i, i + 1);
        if (!st) {
            row_contacts(v, cur, nxt, i, again, rb, rn);
            for (size_t q = 0; q < npairs; q++) {
                box_merge(&iface[q], &rb[q]);
                box_merge(&iface[q], &rn[q]);
            }
        }
        cur = nxt;
    }
    for (size_t q = 0; rows && q < 2 * (size_t)nj * np; q++)
        mg_ivals_free(&rows[q]);
    free(rows);
    free(key[0]);
    free(key[1]);
    free(rb);
    free(sig);
    free(ok);
    an_grid_scratch_free(&gs);
    an_grid_free(g);
    return st;
}

/* Design intervals of every line and the interface boxes of every pair. */
mg_status an_voxel_design(vox_ctx *v, box3 *iface, mg_error *err)
{
    if (!v->per_line)
        return design_tabled(v, iface, err);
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
        for (long j = 0; j < nj; j++)
            line_contacts(v, &v->design[(size_t)(i * nj + j) * np],
                          i + 1 < ni ? &v->design[(size_t)((i + 1) * nj + j) * np] : NULL,
                          j + 1 < nj ? &v->design[(size_t)(i * nj + j + 1) * np] : NULL, i, j, iface, iface);
    return MG_OK;
}
