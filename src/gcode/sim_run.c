/* Running a program through the dexels: binning moves into tiles of rays, sweeping, and
 * the per-move checks (rapids in material, fast plunges, flute length, spindle off). */
#include "gc_internal.h"

#include <math.h>
#include <stdlib.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define TILE 64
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

/* A tile's rays and what its moves share: the geometry of axis k in the machine frame. */
typedef struct tile_geo {
    int k, A, B;
    mg_vec3 D, iD, dA, dB; /* ray direction (and its inverse), steps of a cell along A and B */
    double t0, t1;         /* the rays' extent */
    int lat;               /* across the bit: the axis fixed along a shared column (shared_axis) */
    bool oblique;          /* neither along nor across the bit */
    int sax;               /* oblique: the axis (0: A, 1: B) along which rays share their xy shadow, or -1 */
    double lam;            /* along it, the shadow's parameter shift per cell */
} tile_geo;

/* Oblique rays one cell apart along an axis whose machine step is parallel to the ray's
 * own xy direction lie in one vertical plane: their xy shadows are one line, met by a
 * move's planar region at the same places, shifted in t by lam per cell. Setups tilted
 * about one part axis (45-degree jigs) have such an axis for both oblique directions. */
static int shadow_axis(const tile_geo *G, double *lam)
{
    double dd = G->D.x * G->D.x + G->D.y * G->D.y;
    for (int w = 0; w < 2 && G->oblique; w++) {
        mg_vec3 e = w ? G->dB : G->dA;
        double cr = e.x * G->D.y - e.y * G->D.x, el = sqrt(e.x * e.x + e.y * e.y);
        if (fabs(cr) <= 1e-12 * el * sqrt(dd)) {
            *lam = (e.x * G->D.x + e.y * G->D.y) / dd;
            return w;
        }
    }
    return -1;
}

static tile_geo tile_geometry(const run_ctx *c, int k)
{
    const mg_sim *s = c->s;
    tile_geo G = {.k = k, .A = gc_axis_a(k), .B = gc_axis_b(k), .sax = -1, .lam = 0};
    G.D = mg_gc_setup_dir_to_machine(c->su, (mg_vec3){k == 0, k == 1, k == 2});
    G.dA = mg_v3_scale(mg_gc_setup_dir_to_machine(c->su, (mg_vec3){G.A == 0, G.A == 1, G.A == 2}), s->h[G.A]);
    G.dB = mg_v3_scale(mg_gc_setup_dir_to_machine(c->su, (mg_vec3){G.B == 0, G.B == 1, G.B == 2}), s->h[G.B]);
    G.iD = (mg_vec3){fabs(G.D.x) < 1e-15 ? INFINITY : 1 / G.D.x, fabs(G.D.y) < 1e-15 ? INFINITY : 1 / G.D.y,
                     fabs(G.D.z) < 1e-15 ? INFINITY : 1 / G.D.z};
    G.t0 = mg_v3_get(s->lo, k);
    G.t1 = mg_v3_get(s->hi, k);
    G.lat = shared_axis(c->su, k, G.D);
    G.oblique = fabs(G.D.z) >= 1e-12 && (fabs(G.D.x) >= 1e-12 || fabs(G.D.y) >= 1e-12);
    G.sax = shadow_axis(&G, &G.lam);
    return G;
}

/* One move over the rays of a tile: its ray ranges, its material bounds along the ray,
 * and the ray that lost most to it. */
typedef struct move_pass {
    size_t m;
    const gc_sweep *sw;
    const move_box *b;
    int i0, i1, j0, j1;
    double ka, kb;
    hit h;
    size_t pairs;
} move_pass;

/* Cut ray (i, j) by n spans; keeps the move's largest removal (ties: lowest ray id). */
static bool take(const run_ctx *c, const tile_geo *G, move_pass *mp, int i, int j, const gc_span *sp, int n)
{
    const mg_sim *s = c->s;
    size_t id = gc_ray_index(s, G->k, i, j);
    double removed, mid;
    if (!cut_ray(&s->rays[G->k][id], sp, n, &removed, &mid))
        return false;
    size_t rid = (size_t)G->k * 100000000u + id;
    if (removed > mp->h.len || (removed == mp->h.len && removed > 0 && rid < mp->h.ray)) {
        mp->h.len = removed;
        mp->h.ray = rid;
        mg_vec3 at = {0, 0, 0};
        mg_v3_set(&at, G->A, gc_cell_center(s, G->A, i));
        mg_v3_set(&at, G->B, gc_cell_center(s, G->B, j));
        mg_v3_set(&at, G->k, mid);
        mp->h.at = at;
    }
    return true;
}

/* Whether a ray has material inside the move's extent along it (else it is not counted). */
static gc_ray *ray_in_reach(const run_ctx *c, const tile_geo *G, const move_pass *mp, int i, int j)
{
    gc_ray *ray = &c->s->rays[G->k][gc_ray_index(c->s, G->k, i, j)];
    if (ray->n == 0 || ray->iv[0] >= mp->kb || ray->iv[2 * ray->n - 1] <= mp->ka)
        return NULL;
    return ray;
}

/* The machine point of cell (i, j)'s ray at parameter 0. */
static mg_vec3 ray_origin(const run_ctx *c, const tile_geo *G, int i, int j)
{
    mg_vec3 base = {0, 0, 0};
    mg_v3_set(&base, G->A, gc_cell_center(c->s, G->A, i));
    mg_v3_set(&base, G->B, gc_cell_center(c->s, G->B, j));
    return mg_gc_setup_to_machine(c->su, base);
}

/* The cells x0 + x (x in [0, n]) of a line of rays P0 + x step that can meet the box. */
static bool line_range(const tile_geo *G, const move_pass *mp, mg_vec3 P0, mg_vec3 step, int x0, int x1, int *xa,
                       int *xb)
{
    double a, b;
    row_meets(P0, step, G->D, G->t0, G->t1, mp->b->mlo, mp->b->mhi, &a, &b);
    if (!(a <= b) || b < 0 || a > (double)(x1 - x0))
        return false;
    *xa = a > 0 ? x0 + (int)ceil(a) : x0;
    *xb = b < (double)(x1 - x0) ? x0 + (int)floor(b) : x1;
    return true;
}

/* Rays one by one: the broad phase (material inside the move's box; across the bit, one
 * solve per column above the move), then the move's spans. */
static bool pass_rays(const run_ctx *c, const tile_geo *G, move_pass *mp)
{
    const gc_sweep *sw = mp->sw;
    gc_span sp[MAX_SPANS];
    column col[TILE];
    for (int e = 0; e < TILE; e++)
        col[e].n = -1;
    for (int j = mp->j0; j <= mp->j1; j++) {
        mg_vec3 Pj = ray_origin(c, G, mp->i0, j);
        int ia, ib;
        if (!line_range(G, mp, Pj, G->dA, mp->i0, mp->i1, &ia, &ib))
            continue;
        for (int i = ia; i <= ib; i++) {
            gc_ray *ray = ray_in_reach(c, G, mp, i, j);
            if (!ray)
                continue;
            mg_vec3 P = mg_v3_add(Pj, mg_v3_scale(G->dA, (double)(i - mp->i0)));
            mp->pairs++;
            /* No material where the tool can be along this ray: nothing to solve. */
            double ta = G->t0, tb = G->t1;
            if (G->oblique ? !line_meets(P, G->iD, &ta, &tb, mp->b->mlo, mp->b->mhi) || !gc_ray_meets(ray, ta, tb)
                           : !gc_ray_meets(ray, mp->ka, mp->kb))
                continue;
            const gc_span *use = sp;
            int n;
            column *cl = G->lat >= 0 && P.z >= sw->top ? &col[G->lat == 0 ? i - mp->i0 : j - mp->j0] : NULL;
            if (cl && cl->n >= 0) {
                use = cl->sp;
                n = cl->n;
            } else {
                /* a column's spans serve other rays: not culled by this one's material */
                n = gc_sweep_line(sw, P, G->D, G->t0, G->t1, cl ? NULL : ray, sp, MAX_SPANS);
                if (n < 0)
                    return false;
                if (cl && n <= COL_SPANS) {
                    cl->n = n;
                    memcpy(cl->sp, sp, (size_t)n * sizeof *sp);
                }
            }
            if (!take(c, G, mp, i, j, use, n))
                return false;
        }
    }
    return true;
}

/* A ramp or a helix sweeps a volume between the prisms of its planar region above its
 * lowest and above its highest point, and all of the upper one. On a ray: the band of t
 * between the two (sorted), and the upper prism's spans (their count). */
static void prism_band(const tile_geo *G, const mg_gc_move *m, double z, double *ba, double *bb)
{
    double za = (gc_min(m->a.z, m->b.z) - z) / G->D.z, zb = (gc_max(m->a.z, m->b.z) - z) / G->D.z;
    *ba = gc_max(G->t0, gc_min(za, zb));
    *bb = gc_min(G->t1, gc_max(za, zb));
}

static int upper_prism(const tile_geo *G, const mg_gc_move *m, const gc_span *sh, int ns, double shift, double z,
                       gc_span *sp)
{
    double tz = (gc_max(m->a.z, m->b.z) - z) / G->D.z, lo = G->t0, hi = G->t1;
    if (G->D.z > 0)
        lo = gc_max(lo, tz);
    else
        hi = gc_min(hi, tz);
    int n = 0;
    for (int e = 0; e < ns; e++) {
        double a = gc_max(sh[e].a - shift, lo), b = gc_min(sh[e].b - shift, hi);
        if (b > a)
            sp[n++] = (gc_span){a, b};
    }
    return n;
}

/* A ramp's or a helix's spans on a ray with material in its lower prism: where the ray
 * has none in the band, the upper prism's; else a ramp is solved, and a helix is its
 * upper prism and its chords in the band. The count, or -1 on overflow. */
static int ramp_spans(const tile_geo *G, const gc_sweep *sw, const gc_ray *ray, mg_vec3 P, const gc_span *sh,
                      int ns, double shift, gc_span *sp)
{
    const mg_gc_move *m = sw->m;
    double ba, bb, a, b;
    prism_band(G, m, P.z, &ba, &bb);
    bool band = false;
    for (int e = 0; e < ns && !band; e++)
        band = gc_ray_meets(ray, gc_max(sh[e].a - shift, ba), gc_min(sh[e].b - shift, bb));
    if (band && !m->arc)
        return gc_sweep_segment(m->a, m->b, sw->r, P, G->D, G->t0, G->t1, &a, &b) ? (sp[0] = (gc_span){a, b}, 1) : 0;
    int n = upper_prism(G, m, sh, ns, shift, P.z, sp);
    if (!band || bb <= ba)
        return n;
    /* most chords meet the band's material: solved without their own prism's cull */
    int nc = gc_sweep_chords(sw, P, G->D, ba, bb, NULL, sp + n, MAX_SPANS - n);
    return nc < 0 ? -1 : n + nc;
}

/* Oblique rays sharing their shadow (shadow_axis): per line of them, the move's planar
 * region is met once (gc_sweep_shadow); each ray then takes those spans shifted, above
 * the move's lowest point. That is the swept volume of a level move or a plunge; for a
 * ramp or a helix it holds it, and a ray with material there is solved on its own. */
static bool pass_shadows(const run_ctx *c, const tile_geo *G, move_pass *mp)
{
    const gc_sweep *sw = mp->sw;
    const mg_gc_move *m = sw->m;
    bool exact = gc_sweep_is_prism(sw);
    double zmin = gc_min(m->a.z, m->b.z);
    int o0 = G->sax ? mp->i0 : mp->j0, o1 = G->sax ? mp->i1 : mp->j1;
    int x0 = G->sax ? mp->j0 : mp->i0, x1 = G->sax ? mp->j1 : mp->i1;
    mg_vec3 step = G->sax ? G->dB : G->dA;
    gc_span sh[COL_SPANS], sp[MAX_SPANS];
    for (int o = o0; o <= o1; o++) {
        mg_vec3 P0 = G->sax ? ray_origin(c, G, o, x0) : ray_origin(c, G, x0, o);
        int xa, xb;
        if (!line_range(G, mp, P0, step, x0, x1, &xa, &xb))
            continue;
        int ns = -2; /* not met yet */
        for (int x = xa; x <= xb; x++) {
            int i = G->sax ? o : x, j = G->sax ? x : o;
            gc_ray *ray = ray_in_reach(c, G, mp, i, j);
            if (!ray)
                continue;
            mp->pairs++;
            if (ns == -2)
                ns = gc_sweep_shadow(sw, P0, G->D, sh, COL_SPANS);
            if (ns <= 0)
                break; /* the line's shadow misses the move: so does every ray on it */
            double d = (double)(x - x0), shift = G->lam * d, z = P0.z + d * step.z;
            double lo = G->t0, hi = G->t1, tz = (zmin - z) / G->D.z;
            if (G->D.z > 0)
                lo = gc_max(lo, tz);
            else
                hi = gc_min(hi, tz);
            int n = 0;
            bool any = false;
            for (int e = 0; e < ns; e++) {
                double a = gc_max(sh[e].a - shift, lo), b = gc_min(sh[e].b - shift, hi);
                if (b > a) {
                    sp[n++] = (gc_span){a, b};
                    any = any || gc_ray_meets(ray, a, b);
                }
            }
            if (!any)
                continue;
            if (!exact && (n = ramp_spans(G, sw, ray, mg_v3_add(P0, mg_v3_scale(step, d)), sh, ns, shift, sp)) < 0)
                return false;
            if (!take(c, G, mp, i, j, sp, n))
                return false;
        }
    }
    return true;
}

/* One tile of axis k: its moves in program order over its rays. Returns pairs solved,
 * or SIZE_MAX on failure. */
static size_t run_tile(run_ctx *c, const tile_geo *G, const tiles *T, size_t t, hit *local)
{
    const mg_sim *s = c->s;
    int ti = (int)(t % (size_t)T->ta), tj = (int)(t / (size_t)T->ta);
    size_t pairs = 0;
    for (size_t q = T->start[t]; q < T->start[t + 1]; q++) {
        move_pass mp = {.m = T->list[q], .h = {0, 0, {0, 0, 0}}, .pairs = 0};
        mp.b = &c->box[mp.m];
        mp.sw = &c->sw[mp.m];
        cell_range(s, G->A, mg_v3_get(mp.b->lo, G->A), mg_v3_get(mp.b->hi, G->A), &mp.i0, &mp.i1);
        cell_range(s, G->B, mg_v3_get(mp.b->lo, G->B), mg_v3_get(mp.b->hi, G->B), &mp.j0, &mp.j1);
        mp.i0 = mp.i0 > ti * TILE ? mp.i0 : ti * TILE;
        mp.j0 = mp.j0 > tj * TILE ? mp.j0 : tj * TILE;
        mp.i1 = mp.i1 < ti * TILE + TILE - 1 ? mp.i1 : ti * TILE + TILE - 1;
        mp.j1 = mp.j1 < tj * TILE + TILE - 1 ? mp.j1 : tj * TILE + TILE - 1;
        mp.ka = mg_v3_get(mp.b->lo, G->k);
        mp.kb = mg_v3_get(mp.b->hi, G->k);
        bool shadows = G->sax >= 0 && gc_sweep_has_shadow(mp.sw);
        if (!(shadows ? pass_shadows(c, G, &mp) : pass_rays(c, G, &mp)))
            return SIZE_MAX;
        pairs += mp.pairs;
        if (mp.h.len > HIT_EPS) {
            hit *L = &local[mp.m];
            if (mp.h.len > L->len || (mp.h.len == L->len && mp.h.ray < L->ray))
                *L = mp.h;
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

/* A tile of one axis and its moves: the three axes' tiles run in one parallel loop,
 * the most moves first, so that no long tile is left for the end. Tiles are
 * independent, so the order changes no result. */
typedef struct job {
    int k;
    size_t t, cost;
} job;

static int job_cmp(const void *pa, const void *pb)
{
    const job *a = pa, *b = pb;
    if (a->cost != b->cost)
        return a->cost > b->cost ? -1 : 1;
    if (a->k != b->k)
        return a->k < b->k ? -1 : 1;
    return a->t < b->t ? -1 : (a->t > b->t);
}

static job *make_jobs(const tiles *T, size_t *nj)
{
    size_t n = 0;
    for (int k = 0; k < 3; k++)
        n += (size_t)T[k].ta * (size_t)T[k].tb;
    job *J = malloc((n ? n : 1) * sizeof *J);
    if (!J)
        return NULL;
    size_t q = 0;
    for (int k = 0; k < 3; k++)
        for (size_t t = 0; t < (size_t)T[k].ta * (size_t)T[k].tb; t++)
            J[q++] = (job){k, t, T[k].start[t + 1] - T[k].start[t]};
    qsort(J, n, sizeof *J, job_cmp);
    *nj = n;
    return J;
}

static mg_status run_axes(run_ctx *c, size_t *pairs, mg_error *err)
{
    tiles T[3] = {{0, 0, NULL, NULL}, {0, 0, NULL, NULL}, {0, 0, NULL, NULL}};
    tile_geo G[3];
    bool ok = true;
    for (int k = 0; k < 3; k++) {
        ok = ok && bin_moves(c, k, &T[k]);
        G[k] = tile_geometry(c, k);
    }
    size_t nj = 0, nm = c->g->nmoves, total = 0;
    job *J = ok ? make_jobs(T, &nj) : NULL;
    bool failed = J == NULL;
    long njobs = failed ? 0 : (long)nj;
#pragma omp parallel num_threads(c->s->o.threads > 0 ? c->s->o.threads : omp_get_max_threads())
    {
        hit *local = calloc(nm ? nm : 1, sizeof *local);
        size_t mine = 0;
        bool bad = local == NULL;
#pragma omp for schedule(dynamic, 1)
        for (long q = 0; q < njobs; q++) {
            if (bad)
                continue;
            size_t p = run_tile(c, &G[J[q].k], &T[J[q].k], J[q].t, local);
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
    for (int k = 0; k < 3; k++) {
        free(T[k].start);
        free(T[k].list);
    }
    free(J);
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
    if (st == MG_OK)
        st = run_axes(&c, &pairs, err);
    if (st == MG_OK) {
        rep->dexel_moves += pairs;
        judge(&c, rep);
    }
    release(&c);
    return st;
}
