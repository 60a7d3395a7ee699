/* A bounding volume hierarchy over segments: nearest-segment and ray-parity queries
 * in O(log n) typical time. Built by median splits along the longer axis. */
#include "geom2/kernel.h"

#include <math.h>
#include <stdlib.h>

#define BVH_LEAF 4

static inline double centre(const gseg *s, int axis)
{
    return axis ? 0.5 * (s->bb.miny + s->bb.maxy) : 0.5 * (s->bb.minx + s->bb.maxx);
}

/* Quickselect: order idx[lo..hi) so that element k is in place by centre(axis). */
static void select_k(int32_t *idx, const gseg *segs, int32_t lo, int32_t hi, int32_t k, int axis)
{
    while (hi - lo > 1) {
        int32_t mid = lo + (hi - lo) / 2;
        double pv = centre(&segs[idx[mid]], axis);
        int32_t i = lo, j = hi - 1;
        while (i <= j) {
            while (centre(&segs[idx[i]], axis) < pv)
                i++;
            while (centre(&segs[idx[j]], axis) > pv)
                j--;
            if (i <= j) {
                int32_t t = idx[i];
                idx[i] = idx[j];
                idx[j] = t;
                i++;
                j--;
            }
        }
        if (k <= j)
            hi = j + 1;
        else if (k >= i)
            lo = i;
        else
            return;
    }
}

static mg_bbox2 bb_of(const bvh *t, int32_t start, int32_t count)
{
    mg_bbox2 bb = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (int32_t i = start; i < start + count; i++) {
        const mg_bbox2 *b = &t->segs[t->idx[i]].bb;
        bb.minx = fmin(bb.minx, b->minx);
        bb.miny = fmin(bb.miny, b->miny);
        bb.maxx = fmax(bb.maxx, b->maxx);
        bb.maxy = fmax(bb.maxy, b->maxy);
    }
    return bb;
}

static int32_t build_rec(bvh *t, int32_t start, int32_t count)
{
    int32_t id = (int32_t)t->nnodes++;
    bvh_node *nd = &t->nodes[id];
    nd->bb = bb_of(t, start, count);
    nd->start = start;
    nd->count = count;
    nd->left = nd->right = -1;
    if (count <= BVH_LEAF)
        return id;
    int axis = (nd->bb.maxy - nd->bb.miny) > (nd->bb.maxx - nd->bb.minx);
    int32_t half = count / 2;
    select_k(t->idx, t->segs, start, start + count, start + half, axis);
    int32_t l = build_rec(t, start, half);
    int32_t r = build_rec(t, start + half, count - half);
    t->nodes[id].left = l;
    t->nodes[id].right = r;
    return id;
}

mg_status bvh_build(bvh *t, const gseg *segs, size_t n, mg_error *err)
{
    t->segs = segs;
    t->nsegs = n;
    t->idx = NULL;
    t->nodes = NULL;
    t->nnodes = 0;
    if (n == 0)
        return MG_OK;
    if (n > (size_t)INT32_MAX / 4)
        return mg_fail(err, MG_ERR_UNSUPPORTED, NULL, 0, 0, "too many segments");
    t->idx = malloc(n * sizeof *t->idx);
    t->nodes = malloc(2 * n * sizeof *t->nodes);
    if (!t->idx || !t->nodes) {
        bvh_free(t);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    for (size_t i = 0; i < n; i++)
        t->idx[i] = (int32_t)i;
    build_rec(t, 0, (int32_t)n);
    return MG_OK;
}

void bvh_free(bvh *t)
{
    free(t->idx);
    free(t->nodes);
    t->idx = NULL;
    t->nodes = NULL;
    t->nnodes = 0;
}

static inline double bb_dist2(const mg_bbox2 *b, mg_vec2 p)
{
    double dx = p.x < b->minx ? b->minx - p.x : (p.x > b->maxx ? p.x - b->maxx : 0.0);
    double dy = p.y < b->miny ? b->miny - p.y : (p.y > b->maxy ? p.y - b->maxy : 0.0);
    return dx * dx + dy * dy;
}

double bvh_nearest(const bvh *t, mg_vec2 p, mg_vec2 *q, size_t *seg)
{
    double best = INFINITY;
    mg_vec2 bq = p;
    size_t bs = 0;
    if (t->nnodes == 0)
        return best;
    int32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const bvh_node *nd = &t->nodes[stack[--sp]];
        if (bb_dist2(&nd->bb, p) >= best * best)
            continue;
        if (nd->left < 0) {
            for (int32_t i = nd->start; i < nd->start + nd->count; i++) {
                const gseg *s = &t->segs[t->idx[i]];
                if (bb_dist2(&s->bb, p) >= best * best)
                    continue;
                mg_vec2 qq;
                double d = gseg_dist(s, p, &qq);
                if (d < best) {
                    best = d;
                    bq = qq;
                    bs = (size_t)t->idx[i];
                }
            }
            continue;
        }
        /* visit the nearer child first */
        double dl = bb_dist2(&t->nodes[nd->left].bb, p), dr = bb_dist2(&t->nodes[nd->right].bb, p);
        if (sp + 2 > 128)
            continue; /* cannot happen for a balanced tree of < 2^60 items */
        if (dl < dr) {
            stack[sp++] = nd->right;
            stack[sp++] = nd->left;
        } else {
            stack[sp++] = nd->left;
            stack[sp++] = nd->right;
        }
    }
    if (q)
        *q = bq;
    if (seg)
        *seg = bs;
    return best;
}

bool bvh_any_within(const bvh *t, mg_vec2 p, double r)
{
    if (t->nnodes == 0)
        return false;
    double r2 = r * r;
    int32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const bvh_node *nd = &t->nodes[stack[--sp]];
        if (bb_dist2(&nd->bb, p) >= r2)
            continue;
        if (nd->left < 0) {
            for (int32_t i = nd->start; i < nd->start + nd->count; i++) {
                const gseg *s = &t->segs[t->idx[i]];
                if (bb_dist2(&s->bb, p) >= r2)
                    continue;
                if (gseg_dist(s, p, NULL) < r)
                    return true;
            }
            continue;
        }
        if (sp + 2 > 128)
            continue;
        stack[sp++] = nd->left;
        stack[sp++] = nd->right;
    }
    return false;
}

int bvh_parity(const bvh *t, mg_vec2 p, int axis, int tag)
{
    if (t->nnodes == 0)
        return 0;
    const mg_bbox2 *rb = &t->nodes[0].bb;
    double ex[4] = {rb->maxx - p.x, rb->maxy - p.y, p.x - rb->minx, p.y - rb->miny};
    if (axis < 0) {
        axis = 0;
        for (int k = 1; k < 4; k++)
            if (ex[k] < ex[axis])
                axis = k;
    } else {
        axis &= 1;
        if (ex[axis + 2] < ex[axis])
            axis += 2;
    }
    int cnt = 0;
    int32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const bvh_node *nd = &t->nodes[stack[--sp]];
        const mg_bbox2 *b = &nd->bb;
        bool skip;
        switch (axis) {
        case 0: skip = p.y < b->miny || p.y > b->maxy || b->maxx <= p.x; break;
        case 1: skip = p.x < b->minx || p.x > b->maxx || b->maxy <= p.y; break;
        case 2: skip = p.y < b->miny || p.y > b->maxy || b->minx >= p.x; break;
        default: skip = p.x < b->minx || p.x > b->maxx || b->miny >= p.y; break;
        }
        if (skip)
            continue;
        if (nd->left < 0) {
            for (int32_t i = nd->start; i < nd->start + nd->count; i++) {
                const gseg *s = &t->segs[t->idx[i]];
                if (tag >= 0 && s->tag != tag)
                    continue;
                cnt += gseg_ray_cross(s, p, axis);
            }
            continue;
        }
        if (sp + 2 > 128)
            continue;
        stack[sp++] = nd->left;
        stack[sp++] = nd->right;
    }
    return cnt & 1;
}

double bvh_sdf(const bvh *t, mg_vec2 p, mg_vec2 *grad)
{
    mg_vec2 q;
    size_t si = 0;
    double d = bvh_nearest(t, p, &q, &si);
    double sg = bvh_parity(t, p, -1, -1) ? -1.0 : 1.0;
    if (grad) {
        double dx = p.x - q.x, dy = p.y - q.y, L = hypot(dx, dy);
        if (L > 0) {
            grad->x = sg * dx / L;
            grad->y = sg * dy / L;
        } else if (t->nsegs) {
            /* on the boundary: the normal at the nearest point itself (arcs turn) */
            const gseg *g = &t->segs[si];
            double tq = g->arc ? gseg_param(g, q, 1e-6 * (1.0 + g->r)) : 0.5;
            mg_vec2 tg = gseg_tangent(g, tq >= 0.0 ? tq : 0.5);
            /* turned to point out of the solid (checked just beside p) */
            double h = 1e-7 * (1.0 + fabs(p.x) + fabs(p.y));
            mg_vec2 probe = {p.x + h * tg.y, p.y - h * tg.x};
            double f = bvh_parity(t, probe, -1, -1) ? -1.0 : 1.0;
            grad->x = f * tg.y;
            grad->y = -f * tg.x;
        } else {
            grad->x = grad->y = 0;
        }
    }
    return sg * d;
}

/* ---- public prepared shape ---- */
struct mg_shape_index {
    gseg *segs;
    size_t n;
    bvh tree;
};

mg_status mg_shape_index_new(const mg_shape *s, mg_shape_index **out, mg_error *err)
{
    *out = NULL;
    mg_shape_index *ix = calloc(1, sizeof *ix);
    if (!ix)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    size_t cap = 0;
    mg_status st = gsegs_from_loops(s->loops, s->n, 0, &ix->segs, &ix->n, &cap, err);
    if (st == MG_OK)
        st = bvh_build(&ix->tree, ix->segs, ix->n, err);
    if (st != MG_OK) {
        mg_shape_index_free(ix);
        return st;
    }
    *out = ix;
    return MG_OK;
}

double mg_shape_index_sdf(const mg_shape_index *ix, mg_vec2 p, mg_vec2 *grad)
{
    if (!ix || ix->n == 0) {
        if (grad)
            grad->x = grad->y = 0;
        return INFINITY;
    }
    return bvh_sdf(&ix->tree, p, grad);
}

bool mg_shape_index_contains(const mg_shape_index *ix, mg_vec2 p)
{
    return ix && ix->n && bvh_parity(&ix->tree, p, -1, -1);
}

void mg_shape_index_free(mg_shape_index *ix)
{
    if (!ix)
        return;
    bvh_free(&ix->tree);
    free(ix->segs);
    free(ix);
}
