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

/* Quickselect: order idx[lo..hi) so that element k is in place by its centre cen[2 i +
 * axis] (centre() of segment i, computed once per build). */
static void select_k(int32_t *idx, const double *cen, int32_t lo, int32_t hi, int32_t k, int axis)
{
    while (hi - lo > 1) {
        int32_t mid = lo + (hi - lo) / 2;
        double pv = cen[2 * idx[mid] + axis];
        int32_t i = lo, j = hi - 1;
        while (i <= j) {
            while (cen[2 * idx[i] + axis] < pv)
                i++;
            while (cen[2 * idx[j] + axis] > pv)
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
        /* plain comparisons: fmin/fmax are library calls here */
        bb.minx = b->minx < bb.minx ? b->minx : bb.minx;
        bb.miny = b->miny < bb.miny ? b->miny : bb.miny;
        bb.maxx = b->maxx > bb.maxx ? b->maxx : bb.maxx;
        bb.maxy = b->maxy > bb.maxy ? b->maxy : bb.maxy;
    }
    return bb;
}

static int32_t build_rec(bvh *t, const double *cen, int32_t start, int32_t count)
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
    select_k(t->idx, cen, start, start + count, start + half, axis);
    int32_t l = build_rec(t, cen, start, half);
    int32_t r = build_rec(t, cen, start + half, count - half);
    t->nodes[id].left = l;
    t->nodes[id].right = r;
    return id;
}

/* The tree's arrays for n segments, idx the identity; *empty when n is 0 (nothing to
 * build). */
static mg_status bvh_alloc(bvh *t, const gseg *segs, size_t n, bool *empty, mg_error *err)
{
    t->segs = segs;
    t->nsegs = n;
    t->idx = NULL;
    t->nodes = NULL;
    t->nnodes = 0;
    *empty = n == 0;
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
    return MG_OK;
}

mg_status bvh_build(bvh *t, const gseg *segs, size_t n, mg_error *err)
{
    bool empty;
    mg_status st = bvh_alloc(t, segs, n, &empty, err);
    if (st || empty)
        return st;
    double *cen = malloc(2 * n * sizeof *cen);
    if (!cen) {
        bvh_free(t);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    for (size_t i = 0; i < n; i++) {
        cen[2 * i] = centre(&segs[i], 0);
        cen[2 * i + 1] = centre(&segs[i], 1);
    }
    build_rec(t, cen, 0, (int32_t)n);
    free(cen);
    return MG_OK;
}

/* Nodes over idx[start .. start + count) in the given order, halved by count; a node's
 * box is the union of its children's. */
static int32_t build_seq_rec(bvh *t, int32_t start, int32_t count)
{
    int32_t id = (int32_t)t->nnodes++;
    bvh_node *nd = &t->nodes[id];
    nd->start = start;
    nd->count = count;
    nd->left = nd->right = -1;
    if (count <= BVH_LEAF) {
        nd->bb = bb_of(t, start, count);
        return id;
    }
    int32_t half = count / 2;
    int32_t l = build_seq_rec(t, start, half);
    int32_t r = build_seq_rec(t, start + half, count - half);
    const mg_bbox2 *a = &t->nodes[l].bb, *b = &t->nodes[r].bb;
    mg_bbox2 u = {a->minx < b->minx ? a->minx : b->minx, a->miny < b->miny ? a->miny : b->miny,
                  a->maxx > b->maxx ? a->maxx : b->maxx, a->maxy > b->maxy ? a->maxy : b->maxy};
    nd = &t->nodes[id];
    nd->bb = u;
    nd->left = l;
    nd->right = r;
    return id;
}

mg_status bvh_build_seq(bvh *t, const gseg *segs, size_t n, mg_error *err)
{
    bool empty;
    mg_status st = bvh_alloc(t, segs, n, &empty, err);
    if (st || empty)
        return st;
    build_seq_rec(t, 0, (int32_t)n);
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
                double d = mg_seg_nearest(s, p, &qq);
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
    return bvh_any_within_skip(t, p, r, -1);
}

bool bvh_any_within_skip(const bvh *t, mg_vec2 p, double r, int skip_loop)
{
    return bvh_within_witness(t, p, r, skip_loop, NULL);
}

bool bvh_within_witness(const bvh *t, mg_vec2 p, double r, int skip_loop, size_t *wit)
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
                if (bb_dist2(&s->bb, p) >= r2 || (skip_loop >= 0 && s->loop == skip_loop))
                    continue;
                if (mg_seg_nearest(s, p, NULL) < r) {
                    if (wit)
                        *wit = (size_t)t->idx[i];
                    return true;
                }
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

bool gseg_within(const gseg *s, mg_vec2 p, double r)
{
    return bb_dist2(&s->bb, p) < r * r && mg_seg_nearest(s, p, NULL) < r;
}

int bvh_parity(const bvh *t, mg_vec2 p, int axis, int tag)
{
    return bvh_parity_skip(t, p, axis, tag, -1);
}

int parity_ray_dir(const mg_bbox2 *rb, mg_vec2 p, int axis)
{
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
    return axis;
}

int bvh_parity_skip(const bvh *t, mg_vec2 p, int axis, int tag, int skip_loop)
{
    if (t->nnodes == 0)
        return 0;
    axis = parity_ray_dir(&t->nodes[0].bb, p, axis);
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
                if ((tag >= 0 && s->tag != tag) || (skip_loop >= 0 && s->loop == skip_loop))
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

/* ---- candidate pairs: a dual traversal of the tree against itself ---- */
static inline bool bb_overlap(const mg_bbox2 *a, const mg_bbox2 *b, double pad)
{
    return a->minx <= b->maxx + pad && b->minx <= a->maxx + pad && a->miny <= b->maxy + pad &&
           b->miny <= a->maxy + pad;
}

static int pairs_rec(const bvh *t, int32_t x, int32_t y, double pad, bvh_pair_fn fn, void *user)
{
    const bvh_node *a = &t->nodes[x], *b = &t->nodes[y];
    if (!bb_overlap(&a->bb, &b->bb, pad))
        return 0;
    if (a->left < 0 && b->left < 0) {
        for (int32_t i = a->start; i < a->start + a->count; i++)
            for (int32_t j = x == y ? i + 1 : b->start; j < b->start + b->count; j++) {
                size_t si = (size_t)t->idx[i], sj = (size_t)t->idx[j];
                if (!bb_overlap(&t->segs[si].bb, &t->segs[sj].bb, pad))
                    continue;
                int rc = si < sj ? fn(si, sj, user) : fn(sj, si, user);
                if (rc)
                    return rc;
            }
        return 0;
    }
    int rc;
    if (x == y) {
        if ((rc = pairs_rec(t, a->left, a->left, pad, fn, user)) != 0)
            return rc;
        if ((rc = pairs_rec(t, a->right, a->right, pad, fn, user)) != 0)
            return rc;
        return pairs_rec(t, a->left, a->right, pad, fn, user);
    }
    /* descend into the bigger node (or the only inner one) */
    bool split_a = b->left < 0 || (a->left >= 0 && a->count >= b->count);
    const bvh_node *sp = split_a ? a : b;
    int32_t other = split_a ? y : x;
    if ((rc = pairs_rec(t, sp->left, other, pad, fn, user)) != 0)
        return rc;
    return pairs_rec(t, sp->right, other, pad, fn, user);
}

int seg_pairs_all(const gseg *segs, size_t n, double pad, bvh_pair_fn fn, void *user)
{
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++) {
            if (!bb_overlap(&segs[i].bb, &segs[j].bb, pad))
                continue;
            int rc = fn(i, j, user);
            if (rc)
                return rc;
        }
    return 0;
}

int bvh_pairs(const bvh *t, double pad, bvh_pair_fn fn, void *user)
{
    if (t->nnodes == 0)
        return 0;
    return pairs_rec(t, 0, 0, pad, fn, user);
}

/* Signed distance, closest point *q and the SDF gradient (the outward normal). */
static double bvh_witness(const bvh *t, mg_vec2 p, mg_vec2 *qout, mg_vec2 *grad)
{
    mg_vec2 q = p;
    size_t si = 0;
    double d = bvh_nearest(t, p, &q, &si);
    double sg = bvh_parity(t, p, -1, -1) ? -1.0 : 1.0;
    if (qout)
        *qout = q;
    if (grad) {
        double dx = p.x - q.x, dy = p.y - q.y, L = hypot(dx, dy);
        if (L > 0) {
            grad->x = sg * dx / L;
            grad->y = sg * dy / L;
        } else if (t->nsegs) {
            /* on the boundary: the normal at the nearest point itself (arcs turn) */
            const gseg *g = &t->segs[si];
            double tq = g->arc ? gseg_param(g, q, 1e-6 * (1.0 + g->r)) : 0.5;
            mg_vec2 tg = mg_seg_tangent(g, tq >= 0.0 ? tq : 0.5);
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

double bvh_sdf(const bvh *t, mg_vec2 p, mg_vec2 *grad)
{
    return bvh_witness(t, p, NULL, grad);
}

/* ---- public prepared shape ---- */
struct mg_shape_index {
    mg_shape shape; /* the indexed copy */
    gseg *segs;
    size_t n;
    bvh tree;
    double tol;
};

mg_status mg_shape_index_new(const mg_shape *s, mg_shape_index **out, mg_error *err)
{
    *out = NULL;
    mg_shape_index *ix = calloc(1, sizeof *ix);
    if (!ix)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    size_t cap = 0;
    mg_status st = mg_shape_copy(&ix->shape, s, err);
    if (st == MG_OK)
        st = gsegs_from_loops(s->loops, s->n, 0, &ix->segs, &ix->n, &cap, err);
    if (st == MG_OK)
        st = bvh_build(&ix->tree, ix->segs, ix->n, err);
    if (st != MG_OK) {
        mg_shape_index_free(ix);
        return st;
    }
    ix->tol = MG_TOL_REL * g2_scale_of_loops(s->loops, s->n);
    *out = ix;
    return MG_OK;
}

void mg_shape_index_free(mg_shape_index *ix)
{
    if (!ix)
        return;
    bvh_free(&ix->tree);
    free(ix->segs);
    mg_shape_free(&ix->shape);
    free(ix);
}

const mg_shape *mg_shape_index_shape(const mg_shape_index *ix) { return &ix->shape; }

mg_bbox2 mg_shape_index_bbox(const mg_shape_index *ix)
{
    mg_bbox2 empty = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    return ix->tree.nnodes ? ix->tree.nodes[0].bb : empty;
}

const mg_seg *mg_shape_index_segs(const mg_shape_index *ix, size_t *n)
{
    *n = ix->n;
    return ix->segs;
}

double mg_shape_index_tol(const mg_shape_index *ix) { return ix->tol; }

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

double mg_shape_index_nearest(const mg_shape_index *ix, mg_vec2 p, mg_vec2 *point, mg_vec2 *normal)
{
    if (!ix || ix->n == 0) {
        if (point)
            *point = p;
        if (normal)
            normal->x = normal->y = 0;
        return INFINITY;
    }
    return fabs(bvh_witness(&ix->tree, p, point, normal));
}

/* ---- line queries ---- */

/* Clip [*lo, *hi] of the line p + t d to box b (slab method); false if empty. */
static bool clip_box(const mg_bbox2 *b, mg_vec2 p, mg_vec2 d, double *lo, double *hi)
{
    const double pc[2] = {p.x, p.y}, dc[2] = {d.x, d.y};
    const double bl[2] = {b->minx, b->miny}, bh[2] = {b->maxx, b->maxy};
    for (int k = 0; k < 2; k++) {
        if (dc[k] == 0) {
            if (pc[k] < bl[k] || pc[k] > bh[k])
                return false;
            continue;
        }
        double ta = (bl[k] - pc[k]) / dc[k], tb = (bh[k] - pc[k]) / dc[k];
        if (ta > tb) {
            double x = ta;
            ta = tb;
            tb = x;
        }
        if (ta > *lo)
            *lo = ta;
        if (tb < *hi)
            *hi = tb;
    }
    return *lo <= *hi;
}

/* Grow an interval set's storage to hold at least n doubles. */
static mg_status ivals_reserve(mg_ivals *s, size_t n, mg_error *err)
{
    if (2 * s->cap >= n)
        return MG_OK;
    size_t nc = s->cap ? s->cap : 8;
    while (2 * nc < n)
        nc *= 2;
    double *t = realloc(s->t, 2 * nc * sizeof *t);
    if (!t)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (intervals)");
    s->t = t;
    s->cap = nc;
    return MG_OK;
}

static void sort_doubles(double *t, size_t n)
{
    for (size_t i = 1; i < n; i++) { /* few values per line */
        double x = t[i];
        size_t j = i;
        while (j > 0 && t[j - 1] > x) {
            t[j] = t[j - 1];
            j--;
        }
        t[j] = x;
    }
}

static bool src_inside(const line_src *src, mg_vec2 q)
{
    if (src->tree)
        return bvh_parity(src->tree, q, -1, -1) != 0;
    int c = 0;
    for (size_t i = 0; i < src->n; i++)
        c += gseg_ray_cross(&src->segs[i], q, 0);
    return (c & 1) != 0;
}

static bool src_near(const line_src *src, mg_vec2 q)
{
    if (src->tree)
        return bvh_any_within(src->tree, q, src->tol);
    for (size_t i = 0; i < src->n; i++) {
        const mg_bbox2 *b = &src->segs[i].bb;
        if (q.x < b->minx - src->tol || q.x > b->maxx + src->tol || q.y < b->miny - src->tol ||
            q.y > b->maxy + src->tol)
            continue;
        if (mg_seg_nearest(&src->segs[i], q, NULL) < src->tol)
            return true;
    }
    return false;
}

static mg_status push_hits(const gseg *g, mg_vec2 p, mg_vec2 d, double lo, double hi, mg_ivals *out,
                           size_t *nt, mg_error *err)
{
    double th[2];
    int k = mg_seg_line_hits(g, p, d, th);
    for (int j = 0; j < k; j++) {
        if (th[j] <= lo || th[j] >= hi)
            continue;
        mg_status st = ivals_reserve(out, *nt + 1, err);
        if (st != MG_OK)
            return st;
        out->t[(*nt)++] = th[j];
    }
    return MG_OK;
}

/* Collect the line's hits with the segments into out->t (as scratch), culled by the
 * BVH (if any) against the clipped span [lo, hi]. */
static mg_status collect_hits(const line_src *src, mg_vec2 p, mg_vec2 d, double lo, double hi, double pad,
                              mg_ivals *out, size_t *nt, mg_error *err)
{
    if (!src->tree) {
        for (size_t i = 0; i < src->n; i++) {
            const mg_bbox2 *b = &src->segs[i].bb;
            mg_bbox2 bb = {b->minx - pad, b->miny - pad, b->maxx + pad, b->maxy + pad};
            double a = lo, z = hi;
            if (!clip_box(&bb, p, d, &a, &z))
                continue;
            mg_status st = push_hits(&src->segs[i], p, d, lo, hi, out, nt, err);
            if (st != MG_OK)
                return st;
        }
        return MG_OK;
    }
    const bvh *t = src->tree;
    int32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const bvh_node *nd = &t->nodes[stack[--sp]];
        mg_bbox2 b = {nd->bb.minx - pad, nd->bb.miny - pad, nd->bb.maxx + pad, nd->bb.maxy + pad};
        double a = lo, z = hi;
        if (!clip_box(&b, p, d, &a, &z))
            continue;
        if (nd->left >= 0) {
            if (sp + 2 <= 128) {
                stack[sp++] = nd->left;
                stack[sp++] = nd->right;
            }
            continue;
        }
        for (int32_t i = nd->start; i < nd->start + nd->count; i++) {
            mg_status st = push_hits(&t->segs[t->idx[i]], p, d, lo, hi, out, nt, err);
            if (st != MG_OK)
                return st;
        }
    }
    return MG_OK;
}

/* Does the piece [a, b] of the line (midpoint q) run along the boundary? (the shape is
 * closed: such a piece is inside) */
static bool along_boundary(const line_src *src, mg_vec2 p, mg_vec2 d, double a, double b, mg_vec2 q)
{
    mg_vec2 pa = {p.x + a * d.x, p.y + a * d.y}, pb = {p.x + b * d.x, p.y + b * d.y};
    return src_near(src, q) && src_near(src, pa) && src_near(src, pb);
}

mg_status line_query(const line_src *src, mg_vec2 p, mg_vec2 d, double t0, double t1, mg_ivals *out,
                     mg_error *err)
{
    mg_ivals_clear(out);
    if (!(d.x * d.x + d.y * d.y > 0) || !isfinite(d.x) || !isfinite(d.y))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "zero or non-finite line direction");
    if (src->n == 0 || !(t0 <= t1))
        return MG_OK;
    double pad = 2.0 * src->tol;
    mg_bbox2 bb = src->bb;
    mg_bbox2 big = {bb.minx - pad, bb.miny - pad, bb.maxx + pad, bb.maxy + pad};
    double lo = t0, hi = t1;
    if (!clip_box(&big, p, d, &lo, &hi) || !(hi > lo))
        return MG_OK;
    size_t nt = 0;
    mg_status st = ivals_reserve(out, 2, err);
    if (st == MG_OK) {
        out->t[nt++] = lo;
        st = collect_hits(src, p, d, lo, hi, pad, out, &nt, err);
    }
    if (st == MG_OK)
        st = ivals_reserve(out, 2 * (nt + 1), err);
    if (st != MG_OK)
        return st;
    out->t[nt++] = hi;
    sort_doubles(out->t + 1, nt - 2);
    /* move the break points to the top half; intervals are written from the bottom
     * (interval c reads break points c and up, never overwritten) */
    double *bp = out->t + nt;
    for (size_t k = nt; k-- > 0;)
        bp[k] = out->t[k];
    double eps = 1e-12 * (hi - lo);
    size_t m = 0;
    for (size_t k = 1; k < nt; k++) {
        double a = bp[k - 1], b = bp[k];
        if (b - a <= eps)
            continue;
        double tm = 0.5 * (a + b);
        mg_vec2 q = {p.x + tm * d.x, p.y + tm * d.y};
        if (!src_inside(src, q) && !along_boundary(src, p, d, a, b, q))
            continue;
        /* merge with the previous interval when they touch (or only a duplicate
         * break point lies between them) */
        if (m > 0 && a - out->t[2 * m - 1] <= eps) {
            out->t[2 * m - 1] = b;
            continue;
        }
        out->t[2 * m] = a;
        out->t[2 * m + 1] = b;
        m++;
    }
    out->n = m;
    return MG_OK;
}

mg_status mg_shape_index_line(const mg_shape_index *ix, mg_vec2 p, mg_vec2 d, double t0, double t1,
                              mg_ivals *out, mg_error *err)
{
    line_src src = {NULL, 0, NULL, 0.0, {INFINITY, INFINITY, -INFINITY, -INFINITY}};
    if (ix && ix->n) {
        src.segs = ix->segs;
        src.n = ix->n;
        src.tree = &ix->tree;
        src.tol = ix->tol;
        src.bb = ix->tree.nodes[0].bb;
    }
    return line_query(&src, p, d, t0, t1, out, err);
}
