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
    move_box b = {false, {0, 0, 0}, {0, 0, 0}};
    if (lo.z > c->ztop)
        return b;
    lo.x -= r, lo.y -= r, hi.x += r, hi.y += r;
    hi.z = c->ztop;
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

/* One tile of axis k: its moves in program order over its rays. Returns pairs solved,
 * or SIZE_MAX on failure. */
static size_t run_tile(run_ctx *c, int k, const tiles *T, size_t t, hit *local)
{
    mg_sim *s = c->s;
    int A = gc_axis_a(k), B = gc_axis_b(k);
    int ti = (int)(t % (size_t)T->ta), tj = (int)(t / (size_t)T->ta);
    mg_vec3 D = mg_gc_setup_dir_to_machine(c->su, (mg_vec3){k == 0, k == 1, k == 2});
    double t0 = mg_v3_get(s->lo, k), t1 = mg_v3_get(s->hi, k);
    gc_span sp[MAX_SPANS];
    size_t pairs = 0;
    for (size_t q = T->start[t]; q < T->start[t + 1]; q++) {
        size_t m = T->list[q];
        const move_box *b = &c->box[m];
        int i0, i1, j0, j1;
        cell_range(s, A, mg_v3_get(b->lo, A), mg_v3_get(b->hi, A), &i0, &i1);
        cell_range(s, B, mg_v3_get(b->lo, B), mg_v3_get(b->hi, B), &j0, &j1);
        i0 = i0 > ti * TILE ? i0 : ti * TILE;
        j0 = j0 > tj * TILE ? j0 : tj * TILE;
        i1 = i1 < ti * TILE + TILE - 1 ? i1 : ti * TILE + TILE - 1;
        j1 = j1 < tj * TILE + TILE - 1 ? j1 : tj * TILE + TILE - 1;
        double ka = mg_v3_get(b->lo, k), kb = mg_v3_get(b->hi, k);
        hit h = {0, 0, {0, 0, 0}};
        for (int j = j0; j <= j1; j++)
            for (int i = i0; i <= i1; i++) {
                size_t id = gc_ray_index(s, k, i, j);
                gc_ray *ray = &s->rays[k][id];
                if (ray->n == 0 || ray->iv[0] >= kb || ray->iv[2 * ray->n - 1] <= ka)
                    continue;
                mg_vec3 base = {0, 0, 0};
                mg_v3_set(&base, A, gc_cell_center(s, A, i));
                mg_v3_set(&base, B, gc_cell_center(s, B, j));
                mg_vec3 P = mg_gc_setup_to_machine(c->su, base);
                int n = gc_sweep_line(&c->sw[m], P, D, t0, t1, sp, MAX_SPANS);
                pairs++;
                if (n < 0)
                    return SIZE_MAX;
                double removed = 0, mid = 0;
                for (int e = 0; e < n; e++) {
                    double got = gc_ray_subtract(ray, sp[e].a, sp[e].b);
                    if (got < 0)
                        return SIZE_MAX;
                    if (got > removed)
                        mid = 0.5 * (sp[e].a + sp[e].b);
                    removed += got;
                }
                if (removed > h.len) {
                    h.len = removed;
                    h.ray = (size_t)k * 100000000u + id;
                    h.at = base;
                    mg_v3_set(&h.at, k, mid);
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
        bool chords = m->arc && c->box[i].live && (oblique || m->plane != MG_GC_XY);
        c->sw[i] = (gc_sweep){m, r, NULL, 0, NULL};
        if (chords && !gc_sweep_prepare(&c->sw[i], m, r))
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
