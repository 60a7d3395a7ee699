/* The one evaluated joint: stock and cut prisms of every part, exact membership and
 * line intervals, placement in assembly states. See include/migumi/eval.h. */
#include "migumi/eval.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Relative tolerances of the line/prism tests (directions within this of parallel). */
#define EV_PARALLEL_TOL 1e-13
/* Part centres closer than this (relative to the joint) to the joint centre are not moved
 * by an exploded view. */
#define EV_CENTRE_TOL 1e-9

mg_eval_opts mg_eval_opts_default(void)
{
    return (mg_eval_opts){.radius = NAN, .mode = MG_CUTS_OPENED, .key = 0.0, .air_free = true};
}

mg_status mg_eval_check_radius(double r, const char *what, mg_error *err)
{
    if (!isfinite(r) || r < 0 || r > MG_EVAL_MAX_RADIUS)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0,
                       "%s must be a finite radius in [0, %g] mm (got %g)", what ? what : "bit radius",
                       MG_EVAL_MAX_RADIUS, r);
    return MG_OK;
}

/* ---------------------------------------------------------------- prisms */

static bool bbox2_contains(const mg_bbox2 *b, double x, double y)
{
    return x >= b->minx && x <= b->maxx && y >= b->miny && y <= b->maxy;
}

bool mg_prism_contains(const mg_prism *pr, mg_vec3 q)
{
    mg_vec3 l = mg_frame_to_local(&pr->frame, q);
    if (l.z < pr->zlo || l.z > pr->zhi)
        return false;
    if (!bbox2_contains(&pr->bbox, l.x, l.y))
        return false;
    return pr->index && mg_shape_index_sdf(pr->index, (mg_vec2){l.x, l.y}, NULL) <= 0;
}

static bool line_misses_bbox(const mg_bbox2 *b, mg_vec2 p, mg_vec2 d)
{
    if (b->minx > b->maxx)
        return true;
    /* signed distances of the corners to the line must not all have one sign */
    double s[4];
    double cx[4] = {b->minx, b->maxx, b->maxx, b->minx}, cy[4] = {b->miny, b->miny, b->maxy, b->maxy};
    int pos = 0, neg = 0;
    for (int k = 0; k < 4; k++) {
        s[k] = (cx[k] - p.x) * d.y - (cy[k] - p.y) * d.x;
        if (s[k] > 0)
            pos++;
        else if (s[k] < 0)
            neg++;
    }
    return pos == 4 || neg == 4;
}

/* A line in a prism's frame: its 2D line (p2 + t d2) and the t range of the z slab. */
typedef struct prism_line_geo {
    mg_vec2 p2, d2;
    double t0, t1;
    bool empty;   /* parallel to the slab and outside it */
    bool axial;   /* along the prism axis: one 2D point */
} prism_line_geo;

static prism_line_geo prism_geo(const mg_prism *pr, mg_vec3 p, mg_vec3 d)
{
    prism_line_geo g = {.t0 = -INFINITY, .t1 = INFINITY};
    const mg_frame *f = &pr->frame;
    mg_vec3 q = mg_v3_sub(p, f->origin);
    double Z0 = mg_v3_dot(q, f->n), dZ = mg_v3_dot(d, f->n), dl = mg_v3_len(d);
    g.p2 = (mg_vec2){mg_v3_dot(q, f->u), mg_v3_dot(q, f->v)};
    g.d2 = (mg_vec2){mg_v3_dot(d, f->u), mg_v3_dot(d, f->v)};
    if (fabs(dZ) <= EV_PARALLEL_TOL * dl) {
        g.empty = Z0 < pr->zlo || Z0 > pr->zhi;
    } else {
        double a = (pr->zlo - Z0) / dZ, b = (pr->zhi - Z0) / dZ;
        g.t0 = isnan(fmin(a, b)) ? -INFINITY : fmin(a, b);
        g.t1 = isnan(fmax(a, b)) ? INFINITY : fmax(a, b);
    }
    g.axial = mg_v2_len(g.d2) <= EV_PARALLEL_TOL * dl;
    return g;
}

/* The axial case and the quick rejections; returns true when *out is complete. */
static bool prism_line_trivial(const mg_prism *pr, const prism_line_geo *g, mg_ivals *out, mg_status *st,
                               mg_error *err)
{
    *st = MG_OK;
    if (g->empty || !pr->index)
        return true;
    if (g->axial) {
        if (bbox2_contains(&pr->bbox, g->p2.x, g->p2.y) && mg_shape_index_contains(pr->index, g->p2))
            *st = mg_ivals_push(out, g->t0, g->t1, err);
        return true;
    }
    return line_misses_bbox(&pr->bbox, g->p2, g->d2);
}

mg_status mg_prism_line(const mg_prism *pr, mg_vec3 p, mg_vec3 d, mg_ivals *out, mg_error *err)
{
    mg_ivals_clear(out);
    prism_line_geo g = prism_geo(pr, p, d);
    mg_status st;
    if (prism_line_trivial(pr, &g, out, &st, err))
        return st;
    /* the shape's intervals clipped to the prism's z slab [t0, t1] */
    return mg_shape_index_line(pr->index, g.p2, g.d2, g.t0, g.t1, out, err);
}

/* ---------------------------------------------------------------- line cache */

/* Grid queries (voxels, validation) ask many lines whose 2D line in some prism's frame is
 * the same (a line along x moved along a prism's normal): the prism's 2D intervals,
 * computed unclipped, are kept in a direct-mapped table keyed by the prism and the exact
 * 2D line, and clipped to each line's slab. */
#define EV_CACHE_SLOTS 8192
/* The cache is made only for a scratch that has served this many prism queries: a
 * scratch used for a few lines costs no table. */
#define EV_CACHE_AFTER 512
typedef struct line_entry {
    const mg_prism *pr;
    mg_vec2 p2, d2;
    mg_ivals iv;
} line_entry;
struct mg_eval_line_cache {
    line_entry e[EV_CACHE_SLOTS];
};

static size_t line_hash(const mg_prism *pr, const prism_line_geo *g)
{
    uint64_t h = (uint64_t)(uintptr_t)pr * 0x9e3779b97f4a7c15ULL;
    const double k[4] = {g->p2.x, g->p2.y, g->d2.x, g->d2.y};
    for (int i = 0; i < 4; i++) {
        uint64_t b;
        memcpy(&b, &k[i], sizeof b);
        h = (h ^ b) * 0xff51afd7ed558ccdULL;
        h ^= h >> 33;
    }
    return (size_t)(h % EV_CACHE_SLOTS);
}

static mg_status prism_line_cached(const mg_prism *pr, mg_vec3 p, mg_vec3 d, mg_eval_scratch *s, mg_ivals *out,
                                   mg_error *err)
{
    mg_ivals_clear(out);
    prism_line_geo g = prism_geo(pr, p, d);
    mg_status st;
    if (prism_line_trivial(pr, &g, out, &st, err))
        return st;
    if (!s->cache && ++s->queries <= EV_CACHE_AFTER) {
        mg_ivals_clear(out);
        return mg_shape_index_line(pr->index, g.p2, g.d2, g.t0, g.t1, out, err);
    }
    if (!s->cache && !(s->cache = calloc(1, sizeof *s->cache)))
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (line cache)");
    line_entry *e = &s->cache->e[line_hash(pr, &g)];
    if (e->pr != pr || e->p2.x != g.p2.x || e->p2.y != g.p2.y || e->d2.x != g.d2.x || e->d2.y != g.d2.y) {
        mg_ivals_clear(&e->iv);
        e->pr = NULL;
        st = mg_shape_index_line(pr->index, g.p2, g.d2, -INFINITY, INFINITY, &e->iv, err);
        if (st)
            return st;
        e->pr = pr;
        e->p2 = g.p2;
        e->d2 = g.d2;
    }
    for (size_t i = 0; i < e->iv.n; i++) {
        double a = fmax(e->iv.t[2 * i], g.t0), b = fmin(e->iv.t[2 * i + 1], g.t1);
        if (b >= a && (st = mg_ivals_push(out, a, b, err)))
            return st;
    }
    return MG_OK;
}

/* ---------------------------------------------------------------- parts: lines */

void mg_eval_scratch_free(mg_eval_scratch *s)
{
    if (!s)
        return;
    mg_ivals_free(&s->a);
    mg_ivals_free(&s->c);
    if (s->cache) {
        for (size_t i = 0; i < EV_CACHE_SLOTS; i++)
            mg_ivals_free(&s->cache->e[i].iv);
        free(s->cache);
        s->cache = NULL;
    }
    s->queries = 0;
}

mg_status mg_eval_part_line_local(const mg_eval_part *p, mg_vec3 q, mg_vec3 d, double t0, double t1,
                                  mg_ivals *out, mg_eval_scratch *s, mg_error *err)
{
    mg_ivals_clear(out);
    mg_status st = prism_line_cached(&p->stock, q, d, s, &s->a, err);
    if (st)
        return st;
    for (size_t i = 0; i < s->a.n; i++) {
        double a = fmax(s->a.t[2 * i], t0), b = fmin(s->a.t[2 * i + 1], t1);
        if (b > a && (st = mg_ivals_push(out, a, b, err)))
            return st;
    }
    for (size_t c = 0; c < p->ncuts && out->n > 0; c++) {
        st = prism_line_cached(&p->cuts[c], q, d, s, &s->a, err);
        if (st)
            return st;
        if (s->a.n == 0)
            continue;
        st = mg_ivals_combine(out, &s->a, MG_IV_DIFF, &s->c, err);
        if (st)
            return st;
        mg_ivals t = *out;
        *out = s->c;
        s->c = t;
    }
    return MG_OK;
}

mg_status mg_eval_part_line(const mg_eval_part *p, mg_vec3 p0, mg_vec3 d, double t0, double t1,
                            mg_ivals *out, mg_error *err)
{
    mg_eval_scratch s = {0};
    mg_status st = mg_eval_part_line_local(p, mg_xform_apply(&p->inv, p0), mg_xform_rotate(&p->inv, d),
                                           t0, t1, out, &s, err);
    mg_eval_scratch_free(&s);
    return st;
}

/* ---------------------------------------------------------------- parts: membership */

/* Is q in the open interior of a cut prism (strictly above its floor, strictly inside its
 * profile)? Cuts are open so that the part, stock minus cuts, is closed. */
static bool cut_interior(const mg_prism *pr, mg_vec3 q)
{
    if (!pr->index)
        return false;
    mg_vec3 l = mg_frame_to_local(&pr->frame, q);
    if (!(l.z > pr->zlo) || !(l.z < pr->zhi))
        return false;
    if (!bbox2_contains(&pr->bbox, l.x, l.y))
        return false;
    return mg_shape_index_sdf(pr->index, (mg_vec2){l.x, l.y}, NULL) < 0;
}

static bool stock_closed(const mg_prism *pr, mg_vec3 q)
{
    if (!pr->index)
        return false;
    mg_vec3 l = mg_frame_to_local(&pr->frame, q);
    if (l.z < pr->zlo || l.z > pr->zhi)
        return false;
    if (!bbox2_contains(&pr->bbox, l.x, l.y))
        return false;
    return mg_shape_index_sdf(pr->index, (mg_vec2){l.x, l.y}, NULL) <= 0;
}

bool mg_eval_part_contains_local(const mg_eval_part *p, mg_vec3 q)
{
    if (!stock_closed(&p->stock, q))
        return false;
    for (size_t c = 0; c < p->ncuts; c++)
        if (cut_interior(&p->cuts[c], q))
            return false;
    return true;
}

bool mg_eval_part_contains(const mg_eval_part *p, mg_vec3 world)
{
    return mg_eval_part_contains_local(p, mg_xform_apply(&p->inv, world));
}

/* ---------------------------------------------------------------- placement */

void mg_eval_part_set_xform(mg_eval_part *p, const mg_xform *x)
{
    p->place = *x;
    p->inv = mg_xform_inverse(x);
}

void mg_eval_set_state(mg_eval *e, double key)
{
    e->key = key;
    for (size_t i = 0; i < e->nparts; i++) {
        mg_xform x = mg_joint_placement(e->joint, e->parts[i].index, key);
        mg_eval_part_set_xform(&e->parts[i], &x);
    }
}

void mg_eval_part_bbox(const mg_eval_part *p, mg_vec3 *lo, mg_vec3 *hi)
{
    *lo = (mg_vec3){INFINITY, INFINITY, INFINITY};
    *hi = (mg_vec3){-INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 8; k++) {
        mg_vec3 c = {(k & 1) ? p->hi.x : p->lo.x, (k & 2) ? p->hi.y : p->lo.y, (k & 4) ? p->hi.z : p->lo.z};
        mg_vec3 w = mg_xform_apply(&p->place, c);
        *lo = mg_v3_min(*lo, w);
        *hi = mg_v3_max(*hi, w);
    }
}

mg_vec3 mg_eval_part_center(const mg_eval_part *p)
{
    mg_vec3 lo, hi;
    mg_eval_part_bbox(p, &lo, &hi);
    return mg_v3_scale(mg_v3_add(lo, hi), 0.5);
}

static double shape_min_arc(const mg_shape *s)
{
    double m = INFINITY;
    for (size_t l = 0; l < s->n; l++) {
        const mg_loop *lp = &s->loops[l];
        for (size_t i = 0; i < lp->n; i++) {
            mg_arc a;
            if (mg_seg_arc(lp->v[i], lp->v[(i + 1) % lp->n], &a) && a.r < m)
                m = a.r;
        }
    }
    return m;
}

double mg_eval_part_min_arc_radius(const mg_eval_part *p)
{
    double m = shape_min_arc(&p->stock.shape);
    for (size_t c = 0; c < p->ncuts; c++)
        m = fmin(m, shape_min_arc(&p->cuts[c].shape));
    return m;
}

static mg_vec3 box_centre(const mg_eval_part *p) { return mg_v3_scale(mg_v3_add(p->lo, p->hi), 0.5); }

void mg_eval_explode_offsets(const mg_eval *e, double scale, mg_vec3 *out)
{
    const mg_joint *j = e->joint;
    for (size_t i = 0; i < e->nparts; i++)
        out[i] = (mg_vec3){0, 0, 0};
    if (e->nparts == 0)
        return;
    if (j->nstates > 0) {
        double key = j->states[j->nstates - 1].key;
        for (size_t i = 0; i < e->nparts; i++) {
            mg_vec3 c = box_centre(&e->parts[i]);
            mg_xform x = mg_joint_placement(j, e->parts[i].index, key);
            out[i] = mg_v3_scale(mg_v3_sub(mg_xform_apply(&x, c), c), scale);
        }
        return;
    }
    /* no states: push parts apart along the line from the joint centre to each part */
    mg_vec3 m = {0, 0, 0}, lo = {INFINITY, INFINITY, INFINITY}, hi = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < e->nparts; i++) {
        m = mg_v3_add(m, box_centre(&e->parts[i]));
        lo = mg_v3_min(lo, e->parts[i].lo);
        hi = mg_v3_max(hi, e->parts[i].hi);
    }
    m = mg_v3_scale(m, 1.0 / (double)e->nparts);
    double diag = mg_v3_len(mg_v3_sub(hi, lo));
    for (size_t i = 0; i < e->nparts; i++) {
        mg_vec3 d = mg_v3_sub(box_centre(&e->parts[i]), m);
        double l = mg_v3_len(d);
        if (l < EV_CENTRE_TOL * (diag + 1))
            continue;
        out[i] = mg_v3_scale(d, 0.3 * diag * scale / l);
    }
}

/* ---------------------------------------------------------------- stock projection */

static int cmp_pt(const void *a, const void *b)
{
    const mg_vec2 *p = a, *q = b;
    if (p->x != q->x)
        return p->x < q->x ? -1 : 1;
    if (p->y != q->y)
        return p->y < q->y ? -1 : 1;
    return 0;
}

static double cross2(mg_vec2 o, mg_vec2 a, mg_vec2 b)
{
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

static size_t hull(mg_vec2 *p, size_t n, mg_vec2 *h)
{
    qsort(p, n, sizeof *p, cmp_pt);
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        while (k >= 2 && cross2(h[k - 2], h[k - 1], p[i]) <= 0)
            k--;
        h[k++] = p[i];
    }
    for (size_t i = n - 1, t = k + 1; i-- > 0;) {
        while (k >= t && cross2(h[k - 2], h[k - 1], p[i]) <= 0)
            k--;
        h[k++] = p[i];
    }
    return k > 1 ? k - 1 : k;
}

static void stock_corners(const mg_eval_part *p, const mg_frame *f, mg_vec2 pts[8], double *ztop, double *zbot)
{
    *ztop = -INFINITY;
    *zbot = INFINITY;
    for (int k = 0; k < 8; k++) {
        mg_vec3 c = {(k & 1) ? p->hi.x : p->lo.x, (k & 2) ? p->hi.y : p->lo.y, (k & 4) ? p->hi.z : p->lo.z};
        mg_vec3 l = mg_frame_to_local(f, c);
        pts[k] = (mg_vec2){l.x, l.y};
        *ztop = fmax(*ztop, l.z);
        *zbot = fmin(*zbot, l.z);
    }
}

static mg_status stock_projection(const mg_eval_part *p, const mg_frame *f, mg_shape *out, double *ztop,
                                  double *zbot, mg_error *err)
{
    mg_vec2 pts[8], h[18];
    stock_corners(p, f, pts, ztop, zbot);
    size_t n = hull(pts, 8, h);
    return mg_shape_polygon(h, n, out, err);
}

mg_status mg_eval_stock_projection(const mg_eval_part *p, const mg_frame *f, mg_shape *out,
                                   double *ztop, double *zbot, mg_error *err)
{
    return stock_projection(p, f, out, ztop, zbot, err);
}

/* ---------------------------------------------------------------- build */

static void prism_free(mg_prism *p)
{
    mg_shape_free(&p->shape);
    mg_shape_index_free(p->index);
    p->index = NULL;
}

void mg_eval_free(mg_eval *e)
{
    if (!e)
        return;
    for (size_t i = 0; i < e->nparts; i++) {
        mg_eval_part *p = &e->parts[i];
        prism_free(&p->stock);
        for (size_t c = 0; c < p->ncuts; c++)
            prism_free(&p->cuts[c]);
        free(p->cuts);
        free(p->radius);
    }
    free(e->parts);
    free(e);
}

/* Box, index and nothing else: the shape is set. */
static mg_status prism_prepare(mg_prism *pr, mg_error *err)
{
    pr->bbox = mg_shape_bbox(&pr->shape);
    if (pr->shape.n == 0)
        return MG_OK;
    return mg_shape_index_new(&pr->shape, &pr->index, err);
}

static mg_status build_stock(const mg_stock *s, mg_prism *pr, mg_error *err)
{
    memset(pr, 0, sizeof *pr);
    mg_status st;
    switch (s->kind) {
    case MG_STOCK_BOX:
        pr->frame.origin = s->min;
        pr->frame.u = (mg_vec3){1, 0, 0};
        pr->frame.v = (mg_vec3){0, 1, 0};
        pr->frame.n = (mg_vec3){0, 0, 1};
        pr->zhi = s->max.z - s->min.z;
        st = mg_shape_rect(0, 0, s->max.x - s->min.x, s->max.y - s->min.y, &pr->shape, err);
        break;
    case MG_STOCK_CYLINDER:
        st = mg_frame_from_normal(s->base, s->axis, &pr->frame, err);
        if (st)
            return st;
        pr->zhi = s->length;
        st = mg_shape_circle(s->radius, &pr->shape, err);
        break;
    case MG_STOCK_EXTRUDE:
        pr->frame = s->frame;
        pr->zhi = s->height;
        if (!s->profile)
            return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "extruded stock without a profile");
        st = mg_csg_eval(s->profile, &pr->shape, err);
        break;
    default:
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "unknown stock kind");
    }
    if (st)
        return st;
    return prism_prepare(pr, err);
}

/* open(f ∪ A, r) with A the air around the stock's projection P onto the cut plane: the
 * bit may run out past the stock edge. A is taken inside a box B that holds f and P with
 * 4 r of room, so open(f ∪ (B − P), r) differs from the unbounded opening only outside
 * B − 2 r, which holds no material. The result is then clipped to f: since A misses P,
 * open(f ∪ A, r) ∩ P lies in f, so the part loses the same material, and the stored
 * shape keeps no frame of air whose edges run along the stock's faces (two such frames
 * and the stock section, all sharing those edges, made the exact section booleans lose
 * the whole section of kanawa-tsugi's right member). */
static mg_status open_air_free(const mg_eval_part *p, const mg_prism *pr, const mg_shape *f, double r,
                               mg_shape *out, mg_error *err)
{
    double ztop, zbot;
    mg_shape P = {0}, box = {0}, air = {0}, u = {0}, o = {0};
    mg_status st = mg_eval_stock_projection(p, &pr->frame, &P, &ztop, &zbot, err);
    mg_bbox2 bf = mg_shape_bbox(f), bp = mg_shape_bbox(&P);
    double m = 4 * r + 1;
    if (!st)
        st = mg_shape_rect(fmin(bf.minx, bp.minx) - m, fmin(bf.miny, bp.miny) - m, fmax(bf.maxx, bp.maxx) + m,
                           fmax(bf.maxy, bp.maxy) + m, &box, err);
    if (!st)
        st = mg_shape_boolean(&box, &P, MG_BOOL_DIFFERENCE, &air, err);
    if (!st)
        st = f->n ? mg_shape_boolean(f, &air, MG_BOOL_UNION, &u, err) : mg_shape_copy(&u, &air, err);
    if (!st)
        st = mg_shape_open(&u, r, &o, err);
    if (!st)
        st = mg_shape_boolean(&o, f, MG_BOOL_INTERSECTION, out, err);
    mg_shape_free(&P);
    mg_shape_free(&box);
    mg_shape_free(&air);
    mg_shape_free(&u);
    mg_shape_free(&o);
    return st;
}

static mg_status build_cut(const mg_eval *e, const mg_eval_part *p, const mg_cut *c, mg_prism *pr,
                           double *rc, mg_error *err)
{
    memset(pr, 0, sizeof *pr);
    pr->frame = c->frame;
    pr->zlo = -c->depth;
    pr->zhi = INFINITY;
    *rc = e->mode == MG_CUTS_DESIGN ? 0.0 : mg_cut_radius(e->joint, c, e->radius);
    if (!c->profile)
        return mg_fail(err, MG_ERR_INPUT, NULL, c->line, c->col, "cut without a profile");
    mg_status st = mg_eval_check_radius(*rc, "the cut's bit radius", err);
    if (st)
        return st;
    mg_shape raw = {0};
    st = mg_csg_eval(c->profile, &raw, err);
    if (!st && e->mode == MG_CUTS_OPENED && *rc > 0) {
        if (e->air_free)
            st = open_air_free(p, pr, &raw, *rc, &pr->shape, err);
        else
            st = mg_shape_open(&raw, *rc, &pr->shape, err);
        mg_shape_free(&raw);
    } else {
        pr->shape = raw;
    }
    if (st) {
        mg_shape_free(&pr->shape);
        return st;
    }
    return prism_prepare(pr, err);
}

/* Prefix the message with the part (and cut) it concerns. */
static void name_in_error(mg_error *err, const mg_part *src, const mg_cut *c)
{
    if (!err || !err->msg[0] || !src->name)
        return;
    char m[sizeof err->msg];
    int k = c && c->name ? snprintf(m, sizeof m, "part %.200s, cut %.200s: %s", src->name, c->name, err->msg)
                         : snprintf(m, sizeof m, "part %.200s: %s", src->name, err->msg);
    if (k > 0)
        memcpy(err->msg, m, sizeof m);
    if (c && err->line == 0 && c->line > 0) {
        err->line = c->line;
        err->col = c->col;
    }
}

static mg_status build_part(mg_eval *e, size_t i, mg_error *err)
{
    const mg_part *src = &e->joint->parts[i];
    mg_eval_part *p = &e->parts[i];
    p->src = src;
    p->index = i;
    mg_stock_bbox(&src->stock, &p->lo, &p->hi);
    mg_status st = build_stock(&src->stock, &p->stock, err);
    if (st) {
        name_in_error(err, src, NULL);
        return st;
    }
    p->cuts = calloc(src->ncuts ? src->ncuts : 1, sizeof *p->cuts);
    p->radius = calloc(src->ncuts ? src->ncuts : 1, sizeof *p->radius);
    if (!p->cuts || !p->radius)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t c = 0; c < src->ncuts; c++) {
        p->ncuts = c + 1;
        st = build_cut(e, p, &src->cuts[c], &p->cuts[c], &p->radius[c], err);
        if (st) {
            name_in_error(err, src, &src->cuts[c]);
            return st;
        }
    }
    return MG_OK;
}

mg_status mg_eval_build(const mg_joint *j, const mg_eval_opts *o, mg_eval **out, mg_error *err)
{
    *out = NULL;
    mg_eval_opts d = mg_eval_opts_default();
    if (!o)
        o = &d;
    double r = isnan(o->radius) ? j->tool_radius : o->radius;
    mg_status st = mg_eval_check_radius(r, isnan(o->radius) ? "the joint's tool radius" : "the bit radius", err);
    if (st)
        return st;
    if (o->mode != MG_CUTS_OPENED && o->mode != MG_CUTS_DESIGN && o->mode != MG_CUTS_AS_WRITTEN)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "unknown cut mode %d", (int)o->mode);
    mg_eval *e = calloc(1, sizeof *e);
    if (!e)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    e->joint = j;
    e->mode = o->mode;
    e->radius = o->mode == MG_CUTS_DESIGN ? 0.0 : r;
    e->air_free = o->air_free;
    e->parts = calloc(j->nparts ? j->nparts : 1, sizeof *e->parts);
    if (!e->parts) {
        free(e);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    e->nparts = j->nparts;
    for (size_t i = 0; i < j->nparts && !st; i++)
        st = build_part(e, i, err);
    if (st) {
        mg_eval_free(e);
        return st;
    }
    mg_eval_set_state(e, o->key);
    *out = e;
    return MG_OK;
}

mg_status mg_eval_new(const mg_joint *j, double radius, mg_cut_mode mode, double key, mg_eval **out,
                      mg_error *err)
{
    mg_eval_opts o = mg_eval_opts_default();
    o.radius = radius;
    o.mode = mode;
    o.key = key;
    return mg_eval_build(j, &o, out, err);
}
