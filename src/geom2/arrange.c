/* The arrangement engine: split a soup of segments at all mutual intersections,
 * weld end points within tolerance, group coincident pieces, classify every group
 * with a caller-supplied rule and stitch the kept, oriented pieces into loops.
 *
 * Complexity: candidate pairs come from a dual traversal of a BVH over the segments'
 * boxes, built in O(n) over the chains' own order (O(n log n + k) traversal for k
 * overlapping pairs when the chains are spatially coherent, in both directions: a
 * tall edge meets only the boxes it overlaps); welding uses a hash grid (O(n));
 * classification queries bands over the pieces (pgrid, parity.c). */
#include "geom2/kernel.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define ARR_FEW 32 /* up to this many segments, candidate pairs without a tree */

typedef struct split_rec {
    size_t seg;
    double t;
    mg_vec2 p;
} split_rec;

static int cmp_split(const void *a, const void *b)
{
    const split_rec *x = a, *y = b;
    if (x->seg != y->seg)
        return x->seg < y->seg ? -1 : 1;
    if (x->t != y->t)
        return x->t < y->t ? -1 : 1;
    /* equal parameters: by the point, so that the order of the candidate pairs (of
     * the broad phase) never shows in the pieces */
    if (x->p.x != y->p.x)
        return x->p.x < y->p.x ? -1 : 1;
    if (x->p.y != y->p.y)
        return x->p.y < y->p.y ? -1 : 1;
    return 0;
}

typedef struct vec_split {
    split_rec *d;
    size_t n, cap;
} vec_split;

static int push_split(vec_split *v, size_t seg, double t, mg_vec2 p)
{
    if (v->n == v->cap) {
        size_t nc = v->cap ? 2 * v->cap : 256;
        split_rec *d = realloc(v->d, nc * sizeof *d);
        if (!d)
            return -1;
        v->d = d;
        v->cap = nc;
    }
    split_rec r = {seg, t, p};
    v->d[v->n++] = r;
    return 0;
}

static inline double dist2(mg_vec2 a, mg_vec2 b)
{
    double dx = a.x - b.x, dy = a.y - b.y;
    return dx * dx + dy * dy;
}

/* One allocation carved into n arrays (*slot[i] gets size[i] bytes, 16-byte aligned,
 * not zeroed: the callers write every array before reading it, or clear it): an
 * arrangement's per-piece scratch in a few blocks instead of a malloc per array.
 * Returns the block to free (NULL on failure). */
static void *pool(size_t n, void **const slot[], const size_t size[])
{
    size_t total = 0;
    for (size_t i = 0; i < n; i++)
        total += (size[i] + 15) & ~(size_t)15;
    unsigned char *b = malloc(total + 16);
    if (!b)
        return NULL;
    size_t off = 0;
    for (size_t i = 0; i < n; i++) {
        *slot[i] = b + off;
        off += (size[i] + 15) & ~(size_t)15;
    }
    return b;
}

/* ---- union-find welding on a hash grid ---- */
static size_t uf_find(size_t *par, size_t i)
{
    while (par[i] != i) {
        par[i] = par[par[i]];
        i = par[i];
    }
    return i;
}

static void uf_union(size_t *par, size_t a, size_t b)
{
    a = uf_find(par, a);
    b = uf_find(par, b);
    if (a == b)
        return;
    if (a < b)
        par[b] = a;
    else
        par[a] = b;
}

static uint64_t cell_hash(int64_t ix, int64_t iy)
{
    return mg_mix64((uint64_t)ix * 0x9e3779b97f4a7c15ULL + (uint64_t)iy);
}

/* Weld points within tol: vid[i] in [0, *nv), rep coordinates in *vpos. A hash grid
 * of cells 64 tol wide: a point probes its own cell and, only when it lies within tol
 * of a cell border, the neighbouring ones. */
static mg_status weld(const mg_vec2 *pts, size_t n, double tol, size_t *vid, mg_vec2 **vpos,
                      size_t *nv, mg_error *err)
{
    double h = 64.0 * tol;
    size_t hcap = 16;
    /* the points mostly come in coincident pairs: about n / 2 cells are filled */
    while (hcap < n + n / 2 + 16)
        hcap <<= 1;
    uint32_t *head = NULL, *next = NULL;
    size_t *par = NULL;
    void **slots[] = {(void **)&head, (void **)&next, (void **)&par};
    const size_t sizes[] = {hcap * sizeof *head, (n + 1) * sizeof *next, (n + 1) * sizeof *par};
    void *blk = n < UINT32_MAX ? pool(3, slots, sizes) : NULL;
    mg_status st = MG_OK;
    *vpos = NULL;
    if (!blk) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    const uint32_t NONE = UINT32_MAX;
    memset(head, 0xff, hcap * sizeof *head);
    for (size_t i = 0; i < n; i++) {
        par[i] = i;
        if (i > 0 && pts[i].x == pts[i - 1].x && pts[i].y == pts[i - 1].y) {
            /* the end of one piece and the start of the next, bit for bit: every point
             * within tol of this one is within tol of i - 1 (already probed, or
             * reached through it later), so joining i - 1's cluster is the whole
             * work, and i need not be filed */
            uf_union(par, i, i - 1);
            continue;
        }
        int64_t ix = (int64_t)floor(pts[i].x / h), iy = (int64_t)floor(pts[i].y / h);
        double fx = pts[i].x - (double)ix * h, fy = pts[i].y - (double)iy * h;
        int64_t dx0 = fx < tol ? -1 : 0, dx1 = h - fx < tol ? 1 : 0;
        int64_t dy0 = fy < tol ? -1 : 0, dy1 = h - fy < tol ? 1 : 0;
        size_t own = (size_t)-1;
        for (int64_t dx = dx0; dx <= dx1; dx++)
            for (int64_t dy = dy0; dy <= dy1; dy++) {
                int64_t cx = ix + dx, cy = iy + dy;
                size_t slot = (size_t)(cell_hash(cx, cy) & (hcap - 1));
                while (head[slot] != NONE) {
                    mg_vec2 q = pts[head[slot]];
                    if ((int64_t)floor(q.x / h) == cx && (int64_t)floor(q.y / h) == cy)
                        break;
                    slot = (slot + 1) & (hcap - 1);
                }
                if (dx == 0 && dy == 0)
                    own = slot;
                if (head[slot] == NONE)
                    continue;
                for (uint32_t j = head[slot]; j != NONE; j = next[j])
                    if (dist2(pts[i], pts[j]) <= tol * tol)
                        uf_union(par, i, j);
            }
        next[i] = head[own];
        head[own] = (uint32_t)i;
    }
    /* compact ids: roots are the smallest index of their cluster */
    size_t cnt = 0;
    for (size_t i = 0; i < n; i++) {
        size_t r = uf_find(par, i);
        if (r == i)
            vid[i] = cnt++;
        else
            vid[i] = vid[r];
    }
    *vpos = malloc((cnt + 1) * sizeof **vpos);
    if (!*vpos) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    for (size_t i = 0; i < n; i++)
        if (par[i] == i)
            (*vpos)[vid[i]] = pts[i];
    *nv = cnt;
done:
    free(blk);
    return st;
}

/* ---- classification helpers ---- */
void arr_parity2(const arr_ctx *A, const mg_vec2 p[2], int axis, int out[2][2])
{
    pgrid_parity2(&A->parity, p, axis, out);
}

void arr_probes(const gseg *rep, double at, double delta, mg_vec2 *left, mg_vec2 *right, int *axis)
{
    mg_vec2 m = mg_seg_point(rep, at);
    mg_vec2 t = mg_seg_tangent(rep, at);
    mg_vec2 n = {-t.y, t.x};
    left->x = m.x + delta * n.x;
    left->y = m.y + delta * n.y;
    right->x = m.x - delta * n.x;
    right->y = m.y - delta * n.y;
    *axis = fabs(t.x) > fabs(t.y) ? 1 : 0;
}

/* ---- stitching ---- */
typedef struct dedge {
    size_t from, to, piece;
    int rev;
} dedge;

static mg_vec2 dedge_tangent(const gseg *p, int rev, int at_end)
{
    mg_vec2 t = mg_seg_tangent(p, rev ? (at_end ? 0.0 : 1.0) : (at_end ? 1.0 : 0.0));
    if (rev) {
        t.x = -t.x;
        t.y = -t.y;
    }
    return t;
}

static bool can_merge(mg_vertex A, mg_vertex B, mg_vertex C, double tol, double *nb)
{
    if (A.bulge == 0.0 && B.bulge == 0.0) {
        double ux = B.x - A.x, uy = B.y - A.y, wx = C.x - B.x, wy = C.y - B.y;
        double L = hypot(C.x - A.x, C.y - A.y);
        if (L <= tol)
            return false;
        if (ux * wx + uy * wy <= 0)
            return false;
        if (fabs(ux * wy - uy * wx) / L > 0.25 * tol)
            return false;
        *nb = 0.0;
        return true;
    }
    if (A.bulge == 0.0 || B.bulge == 0.0 || (A.bulge > 0) != (B.bulge > 0))
        return false;
    mg_arc a1, a2;
    if (!mg_seg_arc(A, B, &a1) || !mg_seg_arc(B, C, &a2))
        return false;
    if (fabs(a1.r - a2.r) > 0.25 * tol || hypot(a1.c.x - a2.c.x, a1.c.y - a2.c.y) > 0.25 * tol)
        return false;
    double sw = a1.sweep + a2.sweep;
    if (fabs(sw) > MG_PI * (1.0 + 1e-12))
        return false;
    if (hypot(C.x - A.x, C.y - A.y) <= tol)
        return false;
    *nb = fmax(-1.0, fmin(1.0, tan(sw / 4.0))); /* a half turn within the slack above */
    return true;
}

/* Merge collinear lines and co-circular arcs; returns the new vertex count. */
size_t arr_simplify_loop(mg_vertex *v, size_t n, double tol)
{
    bool changed = true;
    int guard = 0;
    while (changed && n >= 3 && guard++ < 8) {
        changed = false;
        size_t m = 1;
        for (size_t i = 1; i < n; i++) {
            mg_vertex C = v[(i + 1) % n];
            double nb;
            if (can_merge(v[m - 1], v[i], C, tol, &nb)) {
                v[m - 1].bulge = nb;
                changed = true;
            } else {
                v[m++] = v[i];
            }
        }
        n = m;
        /* seam: last -> 0 -> 1 */
        if (n >= 3) {
            double nb;
            if (can_merge(v[n - 1], v[0], v[1], tol, &nb)) {
                v[n - 1].bulge = nb;
                memmove(v, v + 1, (n - 1) * sizeof *v);
                n--;
                changed = true;
            }
        }
    }
    return n;
}

static mg_status emit_loop(const arr_ctx *A, const dedge *E, const size_t *path, size_t np,
                           double tol, mg_shape *out, mg_error *err)
{
    if (np == 0)
        return MG_OK;
    mg_loop l;
    mg_status st = mg_loop_init(&l, np, err);
    if (st != MG_OK)
        return st;
    double area = 0.0, per = 0.0; /* from the pieces' cached geometry */
    for (size_t k = 0; k < np; k++) {
        const dedge *e = &E[path[k]];
        const gseg *p = &A->pieces[e->piece];
        mg_vec2 s = e->rev ? p->b : p->a, t = e->rev ? p->a : p->b;
        l.v[k].x = s.x;
        l.v[k].y = s.y;
        l.v[k].bulge = e->rev ? -p->bulge : p->bulge;
        area += 0.5 * (s.x * t.y - t.x * s.y);
        per += mg_seg_length(p);
    }
    for (size_t k = 0; k < np; k++) {
        if (g2_bulge_is_flat(l.v[k], l.v[(k + 1) % np], tol)) {
            l.v[k].bulge = 0.0;
            continue;
        }
        const gseg *p = &A->pieces[E[path[k]].piece];
        double th = E[path[k]].rev ? -p->sweep : p->sweep;
        if (p->arc) /* the circular segment between chord and arc */
            area += 0.5 * p->r * p->r * (th - sin(th));
    }
    l.n = arr_simplify_loop(l.v, l.n, tol);
    /* loops thinner than the probe distance have no interior (docs/geometry.md §2) */
    if (l.n >= 2 && fabs(area) > 0.5 * MG_PROBE_FACTOR * tol * per && fabs(area) > 0)
        st = mg_shape_add_loop(out, &l, err);
    mg_loop_free(&l);
    return st;
}

static mg_status stitch(const arr_ctx *A, const dedge *E, size_t m, size_t nv, double tol,
                        mg_shape *out, mg_error *err)
{
    mg_status st = MG_OK;
    size_t *start = NULL, *adj = NULL, *fill = NULL, *onpath = NULL, *path = NULL;
    unsigned char *used = NULL;
    void **slots[] = {(void **)&start, (void **)&adj, (void **)&fill, (void **)&used, (void **)&onpath,
                      (void **)&path};
    const size_t sizes[] = {(nv + 1) * sizeof *start, (m + 1) * sizeof *adj, (nv + 1) * sizeof *fill, m + 1,
                            (nv + 1) * sizeof *onpath, (m + 1) * sizeof *path};
    void *blk = pool(6, slots, sizes);
    if (!blk) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    const size_t NONE = (size_t)-1;
    memset(start, 0, (nv + 1) * sizeof *start);
    memset(fill, 0, (nv + 1) * sizeof *fill);
    memset(used, 0, m + 1);
    for (size_t i = 0; i < m; i++)
        start[E[i].from + 1]++;
    for (size_t v = 0; v < nv; v++)
        start[v + 1] += start[v];
    for (size_t i = 0; i < m; i++)
        adj[start[E[i].from] + fill[E[i].from]++] = i;
    for (size_t v = 0; v < nv; v++)
        onpath[v] = NONE;
    for (size_t e0 = 0; e0 < m && st == MG_OK; e0++) {
        if (used[e0])
            continue;
        size_t np = 0;
        path[np++] = e0;
        used[e0] = 1;
        onpath[E[e0].from] = 0;
        size_t cur = E[e0].to;
        while (np > 0 && st == MG_OK) {
            if (onpath[cur] != NONE) {
                size_t pos = onpath[cur];
                st = emit_loop(A, E, path + pos, np - pos, tol, out, err);
                for (size_t k = pos; k < np; k++)
                    onpath[E[path[k]].from] = NONE;
                np = pos;
                if (np == 0)
                    break;
                /* the path now ends at cur again */
            }
            const dedge *last = &E[path[np - 1]];
            size_t best = NONE, nfree = 0;
            for (size_t k = start[cur]; k < start[cur + 1] && nfree < 2; k++)
                if (!used[adj[k]]) {
                    best = adj[k];
                    nfree++;
                }
            /* one way on: it is the best whatever its angle (a finite atan2 beats
             * -INFINITY); else the leftmost turn */
            mg_vec2 tin = {0.0, 0.0};
            if (nfree > 1) {
                tin = dedge_tangent(&A->pieces[last->piece], last->rev, 1);
                best = NONE;
            }
            double bth = -INFINITY, bk = -INFINITY;
            for (size_t k = start[cur]; nfree > 1 && k < start[cur + 1]; k++) {
                size_t ei = adj[k];
                if (used[ei])
                    continue;
                const gseg *p = &A->pieces[E[ei].piece];
                mg_vec2 to = dedge_tangent(p, E[ei].rev, 0);
                double th = atan2(tin.x * to.y - tin.y * to.x, tin.x * to.x + tin.y * to.y);
                double kap = E[ei].rev ? -gseg_curvature(p) : gseg_curvature(p);
                if (th > bth + 1e-9 || (fabs(th - bth) <= 1e-9 && kap > bk)) {
                    best = ei;
                    bth = th;
                    bk = kap;
                }
            }
            if (best == NONE) {
                /* dead end: drop the last piece and back up */
                np--;
                onpath[E[path[np]].from] = NONE;
                cur = E[path[np]].from;
                continue;
            }
            used[best] = 1;
            onpath[cur] = np;
            path[np++] = best;
            cur = E[best].to;
        }
        for (size_t k = 0; k < np; k++)
            onpath[E[path[k]].from] = NONE;
    }
done:
    free(blk);
    return st;
}

/* ---- the driver ---- */
typedef struct split_ctx {
    const gseg *segs;
    double tol;
    vec_split *sp;
} split_ctx;

/* Record where segments i and j split each other; non-zero on allocation failure. */
static int split_pair(size_t i, size_t j, void *user)
{
    const split_ctx *c = user;
    const gseg *g[2] = {&c->segs[i], &c->segs[j]};
    size_t gi[2] = {i, j};
    double tol = c->tol;
    mg_vec2 pt[8];
    int np = gseg_intersect(g[0], g[1], tol, pt);
    for (int k = 0; k < np; k++)
        for (int q = 0; q < 2; q++) {
            if (dist2(pt[k], g[q]->a) <= tol * tol || dist2(pt[k], g[q]->b) <= tol * tol)
                continue;
            double tp = gseg_param(g[q], pt[k], 2.0 * tol);
            if (tp <= 0.0 || tp >= 1.0)
                continue;
            if (push_split(c->sp, gi[q], tp, pt[k]))
                return 1;
        }
    return 0;
}

mg_status arr_run(const gseg *segs, size_t n, double tol, arr_classify_fn fn, void *user,
                  bool need_index, mg_shape *out, mg_error *err)
{
    mg_status st = MG_OK;
    vec_split sp = {0};
    mg_vec2 *pts = NULL, *vpos = NULL;
    size_t *vid = NULL, *order = NULL, *group = NULL, *members = NULL, *vcnt = NULL;
    int *dirs = NULL, *bal = NULL;
    dedge *E = NULL, *E_own = NULL;
    arr_ctx A = {0};
    size_t *pva = NULL, *pvb = NULL;
    void *blk_pts = NULL, *blk_piece = NULL; /* pooled scratch (see pool) */
    if (n == 0)
        return MG_OK;

    /* 1. candidate pairs: a dual traversal of a BVH over the segments' boxes (for a
     * few segments, every pair: no tree to build). The segments come as closed chains
     * (loops, raw offset curves), so the tree keeps their order instead of sorting: a
     * node of consecutive, connected segments is no wider than their boxes together,
     * and the pairs found are the same (the order they come in does not matter) */
    if (n <= ARR_FEW) {
        split_ctx c = {segs, tol, &sp};
        if (seg_pairs_all(segs, n, tol, split_pair, &c))
            goto nomem;
    } else {
        bvh t = {0};
        st = bvh_build_seq(&t, segs, n, err);
        if (st != MG_OK)
            goto out;
        split_ctx c = {segs, tol, &sp};
        int rc = bvh_pairs(&t, tol, split_pair, &c);
        bvh_free(&t);
        if (rc)
            goto nomem;
    }
    if (sp.n) {
        /* counting sort by segment, then insertion sort by parameter (few per segment) */
        size_t *cnt = calloc(n + 1, sizeof *cnt);
        split_rec *tmp = malloc(sp.n * sizeof *tmp);
        if (!cnt || !tmp) {
            free(cnt);
            free(tmp);
            goto nomem;
        }
        for (size_t k = 0; k < sp.n; k++)
            cnt[sp.d[k].seg + 1]++;
        for (size_t i = 0; i < n; i++)
            cnt[i + 1] += cnt[i];
        for (size_t k = 0; k < sp.n; k++)
            tmp[cnt[sp.d[k].seg]++] = sp.d[k];
        free(cnt);
        free(sp.d);
        sp.d = tmp;
        sp.cap = sp.n;
        for (size_t k = 1; k < sp.n; k++) {
            split_rec x = sp.d[k];
            size_t j = k;
            while (j > 0 && cmp_split(&sp.d[j - 1], &x) > 0) {
                sp.d[j] = sp.d[j - 1];
                j--;
            }
            sp.d[j] = x;
        }
    }

    /* 2. pieces */
    size_t cap = n + sp.n + 1;
    A.pieces = malloc(cap * sizeof *A.pieces);
    if (!A.pieces)
        goto nomem;
    {
        size_t k = 0;
        for (size_t i = 0; i < n; i++) {
            const gseg *s = &segs[i];
            if (k >= sp.n || sp.d[k].seg != i) {
                A.pieces[A.npieces++] = *s; /* not split */
                continue;
            }
            mg_vec2 prev = s->a;
            double tprev = 0.0;
            for (; k < sp.n && sp.d[k].seg == i; k++) {
                if (dist2(sp.d[k].p, prev) <= tol * tol)
                    continue;
                gseg *pc = &A.pieces[A.npieces++];
                gseg_make_sub(pc, s, prev, sp.d[k].p, tprev, sp.d[k].t);
                pc->tag = s->tag;
                prev = sp.d[k].p;
                tprev = sp.d[k].t;
            }
            gseg *pc = &A.pieces[A.npieces++];
            gseg_make_sub(pc, s, prev, s->b, tprev, 1.0);
            pc->tag = s->tag;
        }
    }
    free(sp.d);
    sp.d = NULL;

    /* 3. weld end points */
    {
        void **slots[] = {(void **)&pts, (void **)&vid};
        const size_t sizes[] = {2 * A.npieces * sizeof *pts, 2 * A.npieces * sizeof *vid};
        if (!(blk_pts = pool(2, slots, sizes)))
            goto nomem;
    }
    for (size_t i = 0; i < A.npieces; i++) {
        pts[2 * i] = A.pieces[i].a;
        pts[2 * i + 1] = A.pieces[i].b;
    }
    size_t nv = 0;
    st = weld(pts, 2 * A.npieces, tol, vid, &vpos, &nv, err);
    if (st != MG_OK)
        goto out;
    {
        size_t np1 = A.npieces + 1;
        void **slots[] = {(void **)&pva,     (void **)&pvb,  (void **)&order,   (void **)&group,
                          (void **)&members, (void **)&dirs, (void **)&E,       (void **)&vcnt,
                          (void **)&bal};
        const size_t sizes[] = {np1 * sizeof *pva,     np1 * sizeof *pvb,  np1 * sizeof *order,
                                np1 * sizeof *group,   np1 * sizeof *members, np1 * sizeof *dirs,
                                np1 * sizeof *E,       (nv + 1) * sizeof *vcnt, (nv + 1) * sizeof *bal};
        if (!(blk_piece = pool(9, slots, sizes)))
            goto nomem;
    }
    {
        size_t m = 0;
        for (size_t i = 0; i < A.npieces; i++) {
            size_t va = vid[2 * i], vb = vid[2 * i + 1];
            if (va == vb)
                continue;
            const gseg *o = &A.pieces[i];
            if (o->a.x != vpos[va].x || o->a.y != vpos[va].y || o->b.x != vpos[vb].x ||
                o->b.y != vpos[vb].y) {
                gseg g;
                mg_seg_make(&g, vpos[va], vpos[vb], o->bulge);
                g.tag = o->tag;
                A.pieces[m] = g;
            } else if (m != i) {
                A.pieces[m] = *o;
            }
            pva[m] = va;
            pvb[m] = vb;
            m++;
        }
        A.npieces = m;
    }
    free(blk_pts);
    blk_pts = NULL;
    pts = NULL;
    vid = NULL;
    A.tol = tol;
    if (need_index) {
        st = pgrid_build(&A.parity, A.pieces, A.npieces, err);
        if (st != MG_OK)
            goto out;
    }

    /* 4. groups of coincident pieces: same end vertices, same midpoint */
    {
        /* sort by (min vid, max vid) with a counting sort on min vid, then insertion
         * inside buckets (buckets are tiny) */
        size_t *cnt = vcnt;
        memset(cnt, 0, (nv + 1) * sizeof *cnt);
        for (size_t i = 0; i < A.npieces; i++)
            cnt[(pva[i] < pvb[i] ? pva[i] : pvb[i]) + 1]++;
        for (size_t v = 0; v < nv; v++)
            cnt[v + 1] += cnt[v];
        for (size_t i = 0; i < A.npieces; i++) {
            size_t key = pva[i] < pvb[i] ? pva[i] : pvb[i];
            order[cnt[key]++] = i;
        }
    }
    const size_t NONE = (size_t)-1;
    for (size_t i = 0; i < A.npieces; i++)
        group[i] = NONE;
    double ctol = MG_COINCIDE_FACTOR * tol;
    size_t ne = 0;
    for (size_t a = 0; a < A.npieces;) {
        size_t i0 = order[a];
        size_t key = pva[i0] < pvb[i0] ? pva[i0] : pvb[i0];
        size_t b = a;
        while (b < A.npieces && (pva[order[b]] < pvb[order[b]] ? pva[order[b]] : pvb[order[b]]) == key)
            b++;
        for (size_t x = a; x < b; x++) {
            size_t pi = order[x];
            if (group[pi] != NONE)
                continue;
            size_t nm = 0;
            group[pi] = pi;
            members[nm] = pi;
            dirs[nm++] = 1;
            size_t kmax = pva[pi] < pvb[pi] ? pvb[pi] : pva[pi];
            mg_vec2 mid = mg_seg_point(&A.pieces[pi], 0.5);
            for (size_t y = x + 1; y < b; y++) {
                size_t pj = order[y];
                size_t kj = pva[pj] < pvb[pj] ? pvb[pj] : pva[pj];
                if (group[pj] != NONE || kj != kmax)
                    continue;
                mg_vec2 mj = mg_seg_point(&A.pieces[pj], 0.5);
                if (dist2(mid, mj) > ctol * ctol)
                    continue;
                group[pj] = pi;
                members[nm] = pj;
                dirs[nm++] = pva[pj] == pva[pi] ? 1 : -1;
            }
            int keep = fn(&A, &A.pieces[pi], members, dirs, nm, user);
            if (keep != 0) {
                E[ne].piece = pi;
                E[ne].rev = keep < 0;
                E[ne].from = keep < 0 ? pvb[pi] : pva[pi];
                E[ne].to = keep < 0 ? pva[pi] : pvb[pi];
                ne++;
            }
        }
        a = b;
    }

    /* 5. repair: a piece whose classification sits within tolerance of the threshold
     * (micro-loops at nearly tangent joins) can leave vertices with more in- than
     * out-edges. Connect each such vertex to the nearest vertex with the opposite
     * surplus by a straight piece, if it is within MG_REPAIR_FACTOR tol. */
    {
        memset(bal, 0, (nv + 1) * sizeof *bal);
        for (size_t i = 0; i < ne; i++) {
            bal[E[i].from]++;
            bal[E[i].to]--;
        }
        size_t nneg = 0, npos = 0;
        for (size_t v = 0; v < nv; v++) {
            if (bal[v] < 0)
                nneg += (size_t)(-bal[v]);
            else if (bal[v] > 0)
                npos += (size_t)bal[v];
        }
        if (nneg && npos && nneg + npos <= 4096) {
            double rr = MG_REPAIR_FACTOR * tol;
            gseg *np2 = realloc(A.pieces, (A.npieces + nneg + 1) * sizeof *np2);
            if (np2)
                A.pieces = np2;
            /* E lives in the piece block: the longer list gets its own allocation */
            E_own = np2 ? malloc((ne + nneg + 1) * sizeof *E_own) : NULL;
            if (!E_own)
                goto nomem;
            memcpy(E_own, E, ne * sizeof *E);
            E = E_own;
            size_t *posv = malloc((npos + 1) * sizeof *posv), kp = 0;
            if (!posv)
                goto nomem;
            for (size_t v = 0; v < nv; v++)
                if (bal[v] > 0)
                    posv[kp++] = v;
            for (size_t u = 0; u < nv; u++) {
                while (bal[u] < 0) {
                    size_t best = NONE;
                    double bd = rr * rr;
                    for (size_t q = 0; q < kp; q++) {
                        size_t w = posv[q];
                        if (bal[w] > 0 && dist2(vpos[u], vpos[w]) <= bd) {
                            bd = dist2(vpos[u], vpos[w]);
                            best = w;
                        }
                    }
                    if (best == NONE)
                        break;
                    gseg *pc = &A.pieces[A.npieces];
                    mg_seg_make(pc, vpos[u], vpos[best], 0.0);
                    E[ne].piece = A.npieces++;
                    E[ne].rev = 0;
                    E[ne].from = u;
                    E[ne].to = best;
                    ne++;
                    bal[u]++;
                    bal[best]--;
                }
            }
            free(posv);
        }
    }

    /* 6. stitch */
    st = stitch(&A, E, ne, nv, tol, out, err);
    goto out;

nomem:
    st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
out:
    free(sp.d);
    free(blk_pts);
    free(vpos);
    free(blk_piece);
    free(E_own);
    pgrid_free(&A.parity);
    free(A.pieces);
    return st;
}
