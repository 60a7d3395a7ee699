/* Running a program through the dexels: binning moves into tiles of rays, sweeping, and
 * the per-move checks (rapids in material, fast plunges, flute length, spindle off). */
#include "gc_internal.h"

#include <math.h>
#include <stdlib.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define TILE 32
#define HIT_EPS 1e-4 /* mm of material along a ray before a move counts as cutting */
#define MAX_SPANS 64

typedef struct move_box {
    bool live;          /* reaches the box at all */
    mg_vec3 lo, hi;     /* part frame, clipped to the simulation box */
    mg_vec3 mlo, mhi;   /* machine frame, unclipped: what the tool can touch */
} move_box;

typedef struct hit {
    double len;         /* most material one ray lost to this move */
    size_t ray;         /* tie-break: lowest ray id */
    mg_vec3 at;         /* part frame, middle of that removal */
} hit;

typedef struct run_ctx {
    mg_sim *s;
    const mg_gcode *g;
    const mg_gc_setup *su;
    gc_sweep *sw;
    move_box *box;
    hit *hits;
    double ztop;        /* top of the box along the tool, machine z */
    double r, flute, plunge; /* this file's tool: the setup's where given, else the options' */
} run_ctx;

static double box_ztop(const mg_sim *s, const mg_gc_setup *su)
{
    double z = -INFINITY;
    for (int c = 0; c < 8; c++) {
        mg_vec3 p = {(c & 1) ? s->hi.x : s->lo.x, (c & 2) ? s->hi.y : s->lo.y, (c & 4) ? s->hi.z : s->lo.z};
        z = fmax(z, mg_gc_setup_to_machine(su, p).z);
    }
    return z;
}

/* Part-frame box of what a move's tool can touch, clipped to the simulation box. */
static move_box move_bounds(const run_ctx *c, const mg_gc_move *m, double r)
{
    mg_vec3 lo = mg_v3_min(m->a, m->b), hi = mg_v3_max(m->a, m->b);
    if (m->arc) {
        static const int ax[3][2] = {{0, 1}, {2, 0}, {1, 2}};
        for (int k = 0; k < 2; k++) {
            int a = ax[m->plane][k];
            mg_v3_set(&lo, a, mg_v3_get(m->c, a) - m->radius);
            mg_v3_set(&hi, a, mg_v3_get(m->c, a) + m->radius);
        }
    }
    move_box b = {false, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    if (lo.z > c->ztop)
        return b;
    lo.x -= r, lo.y -= r, hi.x += r, hi.y += r;
    hi.z = c->ztop;
    b.mlo = lo;
    b.mhi = hi;
    mg_vec3 plo = {INFINITY, INFINITY, INFINITY}, phi = {-INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 8; k++) {
        mg_vec3 q = {(k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z};
        mg_vec3 p = mg_gc_setup_to_part(c->su, q);
        plo = mg_v3_min(plo, p);
        phi = mg_v3_max(phi, p);
    }
    b.lo = mg_v3_max(plo, c->s->lo);
    b.hi = mg_v3_min(phi, c->s->hi);
    b.live = b.lo.x <= b.hi.x && b.lo.y <= b.hi.y && b.lo.z <= b.hi.z;
    return b;
}

/* Rays (cell index range) of axis `axis` whose centres lie in [a, b]. */
static void cell_range(const mg_sim *s, int axis, double a, double b, int *i0, int *i1)
{
    double lo = mg_v3_get(s->lo, axis), h = s->h[axis];
    double f0 = ceil((a - lo) / h - 0.5 - 1e-9), f1 = floor((b - lo) / h - 0.5 + 1e-9);
    *i0 = (int)fmax(0.0, f0);
    *i1 = (int)fmin((double)(s->n[axis] - 1), f1);
}

typedef struct tiles {
    int ta, tb;         /* tiles along a and b */
    size_t *start;      /* CSR: moves of tile t at list[start[t] .. start[t + 1]) */
    size_t *list;
} tiles;

static bool bin_moves(const run_ctx *c, int k, tiles *T)
{
    const mg_sim *s = c->s;
    int A = gc_axis_a(k), B = gc_axis_b(k);
    T->ta = (s->n[A] + TILE - 1) / TILE;
    T->tb = (s->n[B] + TILE - 1) / TILE;
    size_t nt = (size_t)T->ta * (size_t)T->tb;
    T->start = calloc(nt + 1, sizeof *T->start);
    if (!T->start)
        return false;
    for (int pass = 0; pass < 2; pass++) {
        for (size_t m = 0; m < c->g->nmoves; m++) {
            const move_box *b = &c->box[m];
            if (!b->live)
                continue;
            int i0, i1, j0, j1;
            cell_range(s, A, mg_v3_get(b->lo, A), mg_v3_get(b->hi, A), &i0, &i1);
            cell_range(s, B, mg_v3_get(b->lo, B), mg_v3_get(b->hi, B), &j0, &j1);
            if (i0 > i1 || j0 > j1)
                continue;
            for (int tj = j0 / TILE; tj <= j1 / TILE; tj++)
                for (int ti = i0 / TILE; ti <= i1 / TILE; ti++) {
                    size_t t = (size_t)tj * (size_t)T->ta + (size_t)ti;
                    if (pass == 0)
                        T->start[t + 1]++;
                    else
                        T->list[T->start[t]++] = m;
                }
        }
        if (pass == 0) {
            for (size_t t = 0; t < nt; t++)
                T->start[t + 1] += T->start[t];
            T->list = malloc((T->start[nt] + 1) * sizeof *T->list);
            if (!T->list)
                return false;
        } else {
            /* start[t] advanced to the end of tile t: shift back. */
            for (size_t t = nt; t > 0; t--)
                T->start[t] = T->start[t - 1];
            T->start[0] = 0;
        }
    }
    return true;
}

/* Rays across the tool above a move's top see the whole move, so their intervals depend
 * on their machine xy alone. Where one of the tile's axes is the machine's z, the rays of
 * one column (the other axis's index fixed) share their xy, and one solve serves them
 * all: lat names the axis that stays fixed in a column (0: A, 1: B, -1: no sharing). */
#define COL_SPANS 8
typedef struct column { int n; gc_span sp[COL_SPANS]; } column; /* n < 0: not solved yet */

static int shared_axis(const mg_gc_setup *su, int k, mg_vec3 D)
{
    if (fabs(D.z) >= 1e-12)
        return -1;
    for (int w = 0; w < 2; w++) {
        int ax = w ? gc_axis_a(k) : gc_axis_b(k);
        mg_vec3 e = mg_gc_setup_dir_to_machine(su, (mg_vec3){ax == 0, ax == 1, ax == 2});
        if (e.x == 0 && e.y == 0)
            return w; /* z along B: columns fix A (0); z along A: columns fix B (1) */
    }
    return -1;
}

/* Whether the line P + t D, t in [*ta, *tb], meets the box [lo, hi] (iD = 1 / D, per
 * component; infinite where D's is 0), and where: a cheap exact cull before the oblique
 * solvers. */
static bool line_meets(mg_vec3 P, mg_vec3 iD, double *ta, double *tb, mg_vec3 lo, mg_vec3 hi)
{
    double t0 = *ta, t1 = *tb;
    double p[3] = {P.x, P.y, P.z}, d[3] = {iD.x, iD.y, iD.z}, l[3] = {lo.x, lo.y, lo.z}, u[3] = {hi.x, hi.y, hi.z};
    for (int a = 0; a < 3; a++) {
        if (isinf(d[a])) {
            if (p[a] < l[a] || p[a] > u[a])
                return false;
            continue;
        }
        double x = (l[a] - p[a]) * d[a], y = (u[a] - p[a]) * d[a];
        t0 = gc_max(t0, gc_min(x, y));
        t1 = gc_min(t1, gc_max(x, y));
    }
    *ta = t0;
    *tb = t1;
    return t0 <= t1;
}

/* The rays of a row, P0 + x dA (x real, in cells), whose lines P + t D with t in [t0, t1]
 * meet the box [lo, hi]: x in [*xa, *xb] (empty when *xa > *xb). Per axis the line is
 * inside the box's slab for t between two bounds linear in x (or, where the line keeps
 * that coordinate, for x in an interval); it meets the box where every lower bound is
 * under every upper one. Widened by a cell against rounding: the rays in it are still
 * tested one by one, so this only saves visiting rays that cannot meet the move. */
static void row_meets(mg_vec3 P0, mg_vec3 dA, mg_vec3 D, double t0, double t1, mg_vec3 lo, mg_vec3 hi,
                      double *xa, double *xb)
{
    double al[4] = {t0}, au[4] = {t1}, be[4] = {0}, x0 = -INFINITY, x1 = INFINITY;
    int n = 1;
    for (int m = 0; m < 3; m++) {
        double p = mg_v3_get(P0, m), d = mg_v3_get(D, m), e = mg_v3_get(dA, m);
        double l = mg_v3_get(lo, m) - p, u = mg_v3_get(hi, m) - p;
        if (fabs(d) < 1e-15) { /* as line_meets: the line keeps p + x e */
            if (fabs(e) < 1e-12) {
                if (l > 1e-9 || u < -1e-9)
                    x0 = INFINITY;
                continue;
            }
            x0 = gc_max(x0, gc_min(l / e, u / e));
            x1 = gc_min(x1, gc_max(l / e, u / e));
            continue;
        }
        al[n] = gc_min(l / d, u / d);
        au[n] = gc_max(l / d, u / d);
        be[n++] = -e / d;
    }
    for (int p = 0; p < n; p++)
        for (int q = 0; q < n; q++) {
            /* al[p] + be[p] x <= au[q] + be[q] x */
            double c = be[p] - be[q], rhs = au[q] - al[p];
            if (p == q)
                continue;
            if (fabs(c) < 1e-6) {
                if (rhs < -1e-4)
                    x0 = INFINITY;
            } else if (c > 0) {
                x1 = gc_min(x1, rhs / c);
            } else {
                x0 = gc_max(x0, rhs / c);
            }
        }
    *xa = x0 - 1;
    *xb = x1 + 1;
}

/* Subtract spans from a ray; the most removed and where. False on no memory. */
static bool cut_ray(gc_ray *ray, const gc_span *sp, int n, double *removed, double *mid)
{
    *removed = 0;
    *mid = 0;
    for (int e = 0; e < n; e++) {
        double got = gc_ray_subtract(ray, sp[e].a, sp[e].b);
        if (got < 0)
            return false;
        if (got > *removed)
            *mid = 0.5 * (sp[e].a + sp[e].b);
        *removed += got;
    }
    return true;
}

/* One tile of axis k: its moves in program order over its rays. Returns pairs solved,
 * or SIZE_MAX on failure. */
static size_t run_tile(run_ctx *c, int k, const tiles *T, size_t t, hit *local)
{
    mg_sim *s = c->s;
    int A = gc_axis_a(k), B = gc_axis_b(k);
    int ti = (int)(t % (size_t)T->ta), tj = (int)(t / (size_t)T->ta);
    mg_vec3 D = mg_gc_setup_dir_to_machine(c->su, (mg_vec3){k == 0, k == 1, k == 2});
    mg_vec3 dA = mg_v3_scale(mg_gc_setup_dir_to_machine(c->su, (mg_vec3){A == 0, A == 1, A == 2}), s->h[A]);
    int lat = shared_axis(c->su, k, D);
    bool oblique = fabs(D.z) >= 1e-12 && (fabs(D.x) >= 1e-12 || fabs(D.y) >= 1e-12);
    mg_vec3 iD = {fabs(D.x) < 1e-15 ? INFINITY : 1 / D.x, fabs(D.y) < 1e-15 ? INFINITY : 1 / D.y,
                  fabs(D.z) < 1e-15 ? INFINITY : 1 / D.z};
    double t0 = mg_v3_get(s->lo, k), t1 = mg_v3_get(s->hi, k);
    gc_span sp[MAX_SPANS];
    column col[TILE];
    size_t pairs = 0;
    for (size_t q = T->start[t]; q < T->start[t + 1]; q++) {
        size_t m = T->list[q];
        const move_box *b = &c->box[m];
        const gc_sweep *sw = &c->sw[m];
        int i0, i1, j0, j1;
        cell_range(s, A, mg_v3_get(b->lo, A), mg_v3_get(b->hi, A), &i0, &i1);
        cell_range(s, B, mg_v3_get(b->lo, B), mg_v3_get(b->hi, B), &j0, &j1);
        i0 = i0 > ti * TILE ? i0 : ti * TILE;
        j0 = j0 > tj * TILE ? j0 : tj * TILE;
        i1 = i1 < ti * TILE + TILE - 1 ? i1 : ti * TILE + TILE - 1;
        j1 = j1 < tj * TILE + TILE - 1 ? j1 : tj * TILE + TILE - 1;
        double ka = mg_v3_get(b->lo, k), kb = mg_v3_get(b->hi, k);
        for (int e = 0; e < TILE; e++)
            col[e].n = -1;
        hit h = {0, 0, {0, 0, 0}};
        for (int j = j0; j <= j1; j++) {
            mg_vec3 base = {0, 0, 0};
            mg_v3_set(&base, A, gc_cell_center(s, A, i0));
            mg_v3_set(&base, B, gc_cell_center(s, B, j));
            mg_vec3 Pj = mg_gc_setup_to_machine(c->su, base);
            double xa, xb;
            row_meets(Pj, dA, D, t0, t1, b->mlo, b->mhi, &xa, &xb);
            if (!(xa <= xb) || xb < 0 || xa > (double)(i1 - i0))
                continue;
            int ia = xa > 0 ? i0 + (int)ceil(xa) : i0, ib = xb < (double)(i1 - i0) ? i0 + (int)floor(xb) : i1;
            for (int i = ia; i <= ib; i++) {
                size_t id = gc_ray_index(s, k, i, j);
                gc_ray *ray = &s->rays[k][id];
                if (ray->n == 0 || ray->iv[0] >= kb || ray->iv[2 * ray->n - 1] <= ka)
                    continue;
                mg_vec3 P = mg_v3_add(Pj, mg_v3_scale(dA, (double)(i - i0)));
                pairs++;
                /* No material where the tool can be along this ray: nothing to solve. */
                double ta = t0, tb = t1;
                if (oblique ? !line_meets(P, iD, &ta, &tb, b->mlo, b->mhi) || !gc_ray_meets(ray, ta, tb)
                            : !gc_ray_meets(ray, ka, kb))
                    continue;
                const gc_span *use = sp;
                int n;
                column *cl = lat >= 0 && P.z >= sw->top ? &col[lat == 0 ? i - i0 : j - j0] : NULL;
                if (cl && cl->n >= 0) {
                    use = cl->sp;
                    n = cl->n;
                } else {
                    /* a column's spans serve other rays: not culled by this one's material */
                    n = gc_sweep_line(sw, P, D, t0, t1, cl ? NULL : ray, sp, MAX_SPANS);
                    if (n < 0)
                        return SIZE_MAX;
                    if (cl && n <= COL_SPANS) {
                        cl->n = n;
                        memcpy(cl->sp, sp, (size_t)n * sizeof *sp);
                    }
                }
                double removed, mid;
                if (!cut_ray(ray, use, n, &removed, &mid))
                    return SIZE_MAX;
                if (removed > h.len) {
                    h.len = removed;
                    h.ray = (size_t)k * 100000000u + id;
                    mg_v3_set(&base, A, gc_cell_center(s, A, i));
                    h.at = base;
                    mg_v3_set(&h.at, k, mid);
                }
            }
        }
        if (h.len > HIT_EPS) {
            hit *L = &local[m];
            if (h.len > L->len || (h.len == L->len && h.ray < L->ray))
                *L = h;
        }
    }
    return pairs;
}

/* Merge per-thread hits into the run's (deterministic: largest, then lowest ray id). */
static void merge_hits(hit *into, const hit *from, size_t n)
{
    for (size_t m = 0; m < n; m++)
        if (from[m].len > into[m].len || (from[m].len == into[m].len && from[m].len > 0 && from[m].ray < into[m].ray))
            into[m] = from[m];
}

static mg_status run_axis(run_ctx *c, int k, size_t *pairs, mg_error *err)
{
    tiles T = {0, 0, NULL, NULL};
    if (!bin_moves(c, k, &T)) {
        free(T.start);
        free(T.list);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory binning moves");
    }
    long nt = (long)T.ta * T.tb;
    size_t nm = c->g->nmoves, total = 0;
    bool failed = false;
#pragma omp parallel num_threads(c->s->o.threads > 0 ? c->s->o.threads : omp_get_max_threads())
    {
        hit *local = calloc(nm ? nm : 1, sizeof *local);
        size_t mine = 0;
        bool bad = local == NULL;
#pragma omp for schedule(dynamic, 1)
        for (long t = 0; t < nt; t++) {
            if (bad)
                continue;
            size_t p = run_tile(c, k, &T, (size_t)t, local);
            if (p == SIZE_MAX)
                bad = true;
            else
                mine += p;
        }
#pragma omp critical(gc_merge)
        {
            if (bad)
                failed = true;
            else
                merge_hits(c->hits, local, nm);
            total += mine;
        }
        free(local);
    }
    free(T.start);
    free(T.list);
    *pairs += total;
    if (failed)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory in the dexel sweep");
    return MG_OK;
}

static void note(mg_sim_issue *is, const mg_gcode *g, const mg_gc_move *m, mg_vec3 at, double amount)
{
    if (is->count++ == 0) {
        snprintf(is->file, sizeof is->file, "%s", g->filename ? g->filename : "");
        is->line = m->line;
        is->at = at;
        is->amount = amount;
    }
}

/* Descent rate along the tool (mm/min) of a feed move. */
static double axial_feed(const mg_gc_move *m)
{
    double len = mg_gc_move_length(m), dz = m->b.z - m->a.z;
    return len > 0 && dz < 0 ? m->feed * (-dz) / len : 0.0;
}

static void judge(const run_ctx *c, mg_sim_report *rep)
{
    const mg_gcode *g = c->g;
    const mg_sim_opts *o = &c->s->o;
    for (size_t i = 0; i < g->nmoves; i++) {
        const mg_gc_move *m = &g->moves[i];
        const hit *h = &c->hits[i];
        double len = mg_gc_move_length(m);
        rep->moves++;
        rep->arcs += m->arc;
        if (m->rapid) {
            rep->rapid_moves++;
            rep->rapid_length += len;
            rep->time_s += 60.0 * len / o->rapid_rate;
        } else {
            rep->feed_moves++;
            rep->feed_length += len;
            rep->time_s += 60.0 * len / m->feed;
        }
        if (h->len <= HIT_EPS)
            continue;
        if (m->rapid) {
            note(&rep->rapid_in_material, g, m, h->at, h->len);
            continue;
        }
        double ax = axial_feed(m), depth = c->ztop - fmin(m->a.z, m->b.z);
        if (isfinite(c->plunge) && ax > c->plunge * (1 + 1e-9))
            note(&rep->fast_plunge, g, m, h->at, ax);
        if (isfinite(c->flute) && depth > c->flute + 1e-9)
            note(&rep->too_deep, g, m, h->at, depth);
        if (m->spindle <= 0)
            note(&rep->spindle_off, g, m, h->at, h->len);
    }
    rep->time_s += g->dwell_s;
}

static mg_status prepare(run_ctx *c, mg_error *err)
{
    const mg_gcode *g = c->g;
    size_t nm = g->nmoves ? g->nmoves : 1;
    c->sw = calloc(nm, sizeof *c->sw);
    c->box = calloc(nm, sizeof *c->box);
    c->hits = calloc(nm, sizeof *c->hits);
    if (!c->sw || !c->box || !c->hits)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    /* Arcs need chords only where a ray is neither along nor across the tool or the arc
     * does not lie across it. */
    bool oblique = false;
    for (int k = 0; k < 3; k++) {
        mg_vec3 D = mg_gc_setup_dir_to_machine(c->su, (mg_vec3){k == 0, k == 1, k == 2});
        bool along = fabs(D.x) < 1e-12 && fabs(D.y) < 1e-12, across = fabs(D.z) < 1e-12;
        oblique |= !along && !across;
    }
    double r = c->r;
    for (size_t i = 0; i < g->nmoves; i++) {
        const mg_gc_move *m = &g->moves[i];
        c->box[i] = move_bounds(c, m, r);
        bool level = fabs(m->b.z - m->a.z) < 1e-12; /* solved in closed form for any line */
        bool chords = m->arc && c->box[i].live && ((oblique && !level) || m->plane != MG_GC_XY);
        gc_sweep_init(&c->sw[i], m, r);
        if (chords && !gc_sweep_prepare(&c->sw[i]))
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    return MG_OK;
}

static void release(run_ctx *c)
{
    for (size_t i = 0; c->sw && i < c->g->nmoves; i++)
        gc_sweep_release(&c->sw[i]);
    free(c->sw);
    free(c->box);
    free(c->hits);
}

mg_status mg_sim_run(mg_sim *s, const mg_gcode *g, const mg_gc_setup *setup, mg_sim_report *rep, mg_error *err)
{
    run_ctx c = {.s = s, .g = g, .su = setup};
    c.ztop = box_ztop(s, setup);
    c.r = isfinite(setup->tool_radius) ? setup->tool_radius : s->o.tool_radius;
    c.flute = isfinite(setup->flute) ? setup->flute : s->o.flute;
    c.plunge = isfinite(setup->plunge_feed) ? setup->plunge_feed : s->o.plunge_feed;
    if (!(c.r > 0) || c.r > 1000)
        return mg_fail(err, MG_ERR_INPUT, g->filename, 0, 0, "tool radius must be in (0, 1000] mm");
    mg_status st = prepare(&c, err);
    size_t pairs = 0;
    for (int k = 0; k < 3 && st == MG_OK; k++)
        st = run_axis(&c, k, &pairs, err);
    if (st == MG_OK) {
        rep->dexel_moves += pairs;
        judge(&c, rep);
    }
    release(&c);
    return st;
}
