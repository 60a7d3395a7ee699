/* Ray-parity queries of an arrangement's pieces by bands: the pieces sorted into bands
 * across x (for rays along y) and across y (for rays along x). A query scans the one
 * band its point lies in. gseg_ray_cross rejects, by the same tests a tree would make,
 * every segment whose box the ray misses, so the count over any superset of the
 * segments the ray can meet is the count over all of them: these queries give exactly
 * bvh_parity's answers, with no tree walk. */
#include "geom2/kernel.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#define PG_MAX_BANDS 4096
#define PG_ENTRIES_PER_SEG 12 /* fewer bands when long segments would span too many */

/* Band of coordinate c across axis k: monotone in c (a subtraction, a product by a
 * positive factor, a clamp), so a segment is filed in every band a point of its range
 * can fall in. */
static int32_t band_of(const pgrid *g, int k, double c)
{
    double f = (c - g->lo[k]) * g->inv[k];
    if (!(f > 0))
        return 0;
    if (f >= (double)g->nb[k])
        return g->nb[k] - 1;
    return (int32_t)f;
}

static double seg_lo(const gseg *s, int k) { return k ? s->bb.miny : s->bb.minx; }
static double seg_hi(const gseg *s, int k) { return k ? s->bb.maxy : s->bb.maxx; }

static size_t count_entries(const pgrid *g, int k)
{
    size_t tot = 0;
    for (size_t i = 0; i < g->n; i++)
        tot += (size_t)(band_of(g, k, seg_hi(&g->segs[i], k)) - band_of(g, k, seg_lo(&g->segs[i], k)) + 1);
    return tot;
}

static mg_status build_axis(pgrid *g, int k, size_t per_seg, mg_error *err)
{
    double lo = k ? g->bb.miny : g->bb.minx, hi = k ? g->bb.maxy : g->bb.maxx;
    size_t want = g->n / 2 + 1;
    int32_t nb = (int32_t)(want < PG_MAX_BANDS ? want : PG_MAX_BANDS);
    size_t tot;
    for (;;) {
        g->nb[k] = nb;
        g->lo[k] = lo;
        g->inv[k] = hi > lo ? (double)nb / (hi - lo) : 0.0;
        tot = count_entries(g, k);
        if (nb == 1 || tot <= per_seg * g->n)
            break;
        nb /= 2;
    }
    /* one block: boxes, then band starts, items and the fill cursors */
    size_t nt = tot ? tot : 1;
    unsigned char *blk = malloc(nt * sizeof(pg_box) + (2 * (size_t)nb + 1 + nt) * sizeof(int32_t));
    if (!blk)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    g->blk[k] = blk;
    g->boxes[k] = (pg_box *)blk;
    g->start[k] = (int32_t *)(blk + nt * sizeof(pg_box));
    g->items[k] = g->start[k] + nb + 1;
    int32_t *fill = g->items[k] + nt;
    memset(g->start[k], 0, ((size_t)nb + 1) * sizeof *g->start[k]);
    for (size_t i = 0; i < g->n; i++)
        for (int32_t b = band_of(g, k, seg_lo(&g->segs[i], k)); b <= band_of(g, k, seg_hi(&g->segs[i], k)); b++)
            g->start[k][b + 1]++;
    for (int32_t b = 0; b < nb; b++)
        g->start[k][b + 1] += g->start[k][b];
    memcpy(fill, g->start[k], (size_t)nb * sizeof *fill);
    for (size_t i = 0; i < g->n; i++) {
        const gseg *s = &g->segs[i];
        for (int32_t b = band_of(g, k, seg_lo(s, k)); b <= band_of(g, k, seg_hi(s, k)); b++) {
            /* the box in band order: across the band, then along the rays */
            g->boxes[k][fill[b]] = (pg_box){seg_lo(s, k), seg_hi(s, k), seg_lo(s, !k), seg_hi(s, !k)};
            g->items[k][fill[b]++] = (int32_t)i;
        }
    }
    return MG_OK;
}

mg_status pgrid_build(pgrid *g, const gseg *segs, size_t n, mg_error *err)
{
    return pgrid_build_sized(g, segs, n, PG_ENTRIES_PER_SEG, err);
}

mg_status pgrid_build_sized(pgrid *g, const gseg *segs, size_t n, size_t per_seg, mg_error *err)
{
    memset(g, 0, sizeof *g);
    g->segs = segs;
    g->n = n;
    if (n == 0)
        return MG_OK;
    if (n > (size_t)INT32_MAX / PG_ENTRIES_PER_SEG)
        return mg_fail(err, MG_ERR_UNSUPPORTED, NULL, 0, 0, "too many segments (%zu)", n);
    mg_bbox2 bb = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < n; i++) { /* the box a tree's root would have */
        const mg_bbox2 *b = &segs[i].bb;
        bb.minx = b->minx < bb.minx ? b->minx : bb.minx;
        bb.miny = b->miny < bb.miny ? b->miny : bb.miny;
        bb.maxx = b->maxx > bb.maxx ? b->maxx : bb.maxx;
        bb.maxy = b->maxy > bb.maxy ? b->maxy : bb.maxy;
    }
    g->bb = bb;
    mg_status st = build_axis(g, 0, per_seg, err);
    if (st == MG_OK)
        st = build_axis(g, 1, per_seg, err);
    if (st != MG_OK)
        pgrid_free(g);
    return st;
}

void pgrid_free(pgrid *g)
{
    for (int k = 0; k < 2; k++)
        free(g->blk[k]);
    memset(g, 0, sizeof *g);
}

/* Crossings of the ray from p with the segments of p's band, per tag 0 and 1. */
static void band_counts(const pgrid *g, mg_vec2 p, int axis, int cnt[2])
{
    int d = parity_ray_dir(&g->bb, p, axis); /* as bvh_parity picks it */
    int k = (d & 1) ? 0 : 1; /* a ray along y scans the bands across x */
    double c = k ? p.y : p.x, a = k ? p.x : p.y; /* across the bands, along the ray */
    int32_t b = band_of(g, k, c);
    bool up = d < 2;
    for (int32_t i = g->start[k][b]; i < g->start[k][b + 1]; i++) {
        /* gseg_ray_cross's own first tests, made here on the band's copy of the box */
        const pg_box *x = &g->boxes[k][i];
        if (c < x->lo || c > x->hi || (up ? x->ahi <= a : x->alo >= a))
            continue;
        const gseg *s = &g->segs[g->items[k][i]];
        if (s->tag == 0 || s->tag == 1)
            cnt[s->tag] += gseg_ray_cross(s, p, d);
    }
}

void pgrid_parity2(const pgrid *g, const mg_vec2 p[2], int axis, int out[2][2])
{
    for (int q = 0; q < 2; q++) {
        int cnt[2] = {0, 0};
        if (g->n)
            band_counts(g, p[q], axis, cnt);
        out[q][0] = cnt[0] & 1;
        out[q][1] = cnt[1] & 1;
    }
}

double pgrid_clearance(const pgrid *g, mg_vec2 p, double r, const size_t *skip, size_t nskip)
{
    double best = r;
    if (g->n == 0)
        return best;
    /* the bands across x that a point within r of p can be filed in */
    int32_t b0 = band_of(g, 0, p.x - r), b1 = band_of(g, 0, p.x + r);
    for (int32_t b = b0; b <= b1; b++)
        for (int32_t i = g->start[0][b]; i < g->start[0][b + 1]; i++) {
            const pg_box *x = &g->boxes[0][i];
            if (p.x < x->lo - best || p.x > x->hi + best || p.y < x->alo - best || p.y > x->ahi + best)
                continue;
            size_t id = (size_t)g->items[0][i], k = 0;
            while (k < nskip && skip[k] != id)
                k++;
            if (k < nskip)
                continue;
            double dd = mg_seg_nearest(&g->segs[id], p, NULL);
            if (dd < best)
                best = dd;
        }
    return best;
}

/* bvh_parity(tree over segs, p, axis, -1): the crossings of every segment of p's band. */
int pgrid_parity(const pgrid *g, mg_vec2 p, int axis)
{
    if (g->n == 0)
        return 0;
    int d = parity_ray_dir(&g->bb, p, axis);
    int k = (d & 1) ? 0 : 1;
    double c = k ? p.y : p.x, a = k ? p.x : p.y;
    int32_t b = band_of(g, k, c);
    bool up = d < 2;
    int cnt = 0;
    for (int32_t i = g->start[k][b]; i < g->start[k][b + 1]; i++) {
        const pg_box *x = &g->boxes[k][i];
        if (c < x->lo || c > x->hi || (up ? x->ahi <= a : x->alo >= a))
            continue;
        cnt += gseg_ray_cross(&g->segs[g->items[k][i]], p, d);
    }
    return cnt & 1;
}

/* bvh_any_within's answer: a segment whose box is closer than r (bb_dist2 < r^2) and
 * that is itself closer than r. Such a box overlaps (p.x - r, p.x + r), so it is filed
 * in a band from band_of(p.x - r) to band_of(p.x + r) (band_of is monotone). */
bool pgrid_any_within(const pgrid *g, mg_vec2 p, double r, size_t *wit)
{
    if (g->n == 0)
        return false;
    double r2 = r * r;
    int32_t b0 = band_of(g, 0, p.x - r), b1 = band_of(g, 0, p.x + r);
    for (int32_t b = b0; b <= b1; b++)
        for (int32_t i = g->start[0][b]; i < g->start[0][b + 1]; i++) {
            const pg_box *x = &g->boxes[0][i]; /* minx, maxx, miny, maxy */
            double dx = p.x < x->lo ? x->lo - p.x : (p.x > x->hi ? p.x - x->hi : 0.0);
            double dy = p.y < x->alo ? x->alo - p.y : (p.y > x->ahi ? p.y - x->ahi : 0.0);
            if (dx * dx + dy * dy >= r2)
                continue;
            size_t id = (size_t)g->items[0][i];
            if (mg_seg_nearest(&g->segs[id], p, NULL) < r) {
                if (wit)
                    *wit = id;
                return true;
            }
        }
    return false;
}

bool pgrid_crowded(const pgrid *g)
{
    /* bands hold on average this many entries: beyond it a tree walk is cheaper */
    return g->n > 0 && g->start[0][g->nb[0]] > 64 * (int32_t)g->nb[0];
}
