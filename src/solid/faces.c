/* Exact meshes of parts with cuts from several directions (any directions, oblique ones
 * included): the part is stock - U cuts, every prism first made a polyhedron (each arc
 * of its profile replaced by chords on one angular grid per circle, on the radius that
 * keeps a full step's area, as the layered mesher does), then every face of the result is
 * found plane by plane.
 *
 * Every face of (polyhedral stock) - U (polyhedral cuts) lies in the plane of a face of
 * one of the prisms. For each such plane P (normal N), the part's one-sided limit
 * sections S+ (points x of P with x + eps N inside, eps -> 0+) and S- are exact 2D
 * polygons: a prism crossing P contributes its section (an affine image of its profile,
 * or rectangles when its axis lies in P, the line through its profile classified on the
 * side of the limit so that a wall lying in P counts on its own side only), a prism whose
 * floor or top lies in P counts on its side only. The faces in P are S- \ S+ (outward +N)
 * and S+ \ S- (outward -N), triangulated by ear clipping. Vertices of all faces are
 * welded, and a vertex of one face lying inside an edge of another (an edge where two
 * faces of one plane meet a single face of another) splits that edge: the mesh is closed
 * with planar faces exact and curved walls chords of the cylinders. */
#include "solid_internal.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define FC_WELD 1e-6     /* mm: vertices of two faces closer than this are one */
#define FC_SIDE 1e-9     /* mm: a profile vertex this close to a line lies on it */
#define FC_PAR 1e-9      /* cosine: a prism axis this close to a plane is parallel */
#define FC_SLIVER 1e-9   /* mm^2: face loops smaller than this are rounding */

/* A polyhedral prism {o + x u + y v + z n : (x, y) in s, zlo <= z <= zhi}. */
typedef struct pprism {
    mg_vec3 o, u, v, n;
    double zlo, zhi;
    mg_shape s;
    mg_vec3 lo, hi; /* box of the prism clipped to the stock box */
} pprism;

typedef struct fplane { mg_vec3 N; double d; } fplane;

typedef struct fctx {
    lctx c;
    pprism *pr;   /* pr[0] = the stock, then the cuts */
    size_t npr;
    mg_vec3 lo, hi;
    /* weld grid */
    size_t *head, nhead;
    size_t *next, capnext;
} fctx;

/* ---------------------------------------------------------------- polygonal prisms */

static double arc_angle(const mg_arc *a, double ang)
{
    double rel = a->sweep >= 0 ? ang - a->a0 : a->a0 - ang;
    rel = fmod(rel, 2 * MG_PI);
    return rel < 0 ? rel + 2 * MG_PI : rel;
}

typedef struct v2list { mg_vertex *a; size_t n, cap; } v2list;

static bool v2_push(v2list *l, double x, double y)
{
    if (l->n == l->cap) {
        size_t nc = l->cap ? 2 * l->cap : 64;
        mg_vertex *na = realloc(l->a, nc * sizeof *na);
        if (!na)
            return false;
        l->a = na;
        l->cap = nc;
    }
    l->a[l->n++] = (mg_vertex){x, y, 0};
    return true;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The arc's interior chord points: the circle's grid angles 2 pi g / N strictly inside
 * the sweep and a quarter step away from its ends (N from the tolerance as in the
 * layered mesher, so equal circles get equal points). */
static bool arc_points(const mg_arc *a, double tol, v2list *out)
{
    double x = 1 - 0.6 * tol / a->r;
    double dt = x > -1 ? 2 * acos(x) : MG_PI;
    size_t N = (size_t)ceil(2 * MG_PI / fmin(dt, MG_PI / 4));
    if (N > 1u << 16)
        N = 1u << 16;
    double step = 2 * MG_PI / (double)N, sw = fabs(a->sweep), gap = 0.25 * step;
    double rr = a->r * sqrt(step / sin(step));
    size_t cap = (size_t)(sw / step) + 2, k = 0;
    double *rel = malloc(cap * sizeof *rel);
    if (!rel)
        return false;
    for (size_t g = 0; g < N && k < cap; g++) {
        double r = arc_angle(a, step * (double)g);
        if (r > gap && r < sw - gap)
            rel[k++] = r;
    }
    qsort(rel, k, sizeof *rel, cmp_d);
    bool ok = true;
    for (size_t i = 0; i < k && ok; i++) {
        double ang = a->a0 + (a->sweep >= 0 ? rel[i] : -rel[i]);
        ok = v2_push(out, a->c.x + rr * cos(ang), a->c.y + rr * sin(ang));
    }
    free(rel);
    return ok;
}

static mg_status polygonise(const mg_shape *s, double tol, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    mg_loop *L = calloc(s->n ? s->n : 1, sizeof *L);
    v2list pts = {0};
    bool ok = L != NULL;
    for (size_t l = 0; l < s->n && ok; l++) {
        const mg_loop *lp = &s->loops[l];
        pts.n = 0;
        for (size_t i = 0; i < lp->n && ok; i++) {
            mg_vertex a = lp->v[i], b = lp->v[(i + 1) % lp->n];
            mg_arc arc;
            ok = v2_push(&pts, a.x, a.y);
            if (ok && a.bulge != 0 && mg_seg_arc(a, b, &arc))
                ok = arc_points(&arc, tol, &pts);
        }
        if (ok) {
            L[l].v = malloc(pts.n * sizeof *L[l].v);
            ok = L[l].v != NULL;
            if (ok) {
                memcpy(L[l].v, pts.a, pts.n * sizeof *pts.a);
                L[l].n = pts.n;
            }
        }
    }
    mg_status st = ok ? mg_shape_from_loops(L, s->n, out, err) : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t l = 0; L && l < s->n; l++)
        free(L[l].v);
    free(L);
    free(pts.a);
    return st;
}

static mg_vec3 pr_point(const pprism *q, double x, double y, double z)
{
    return mg_v3_add(q->o, mg_v3_add(mg_v3_add(mg_v3_scale(q->u, x), mg_v3_scale(q->v, y)), mg_v3_scale(q->n, z)));
}

static mg_status make_prism(const fctx *f, const mg_prism *src, double tol, pprism *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    out->o = src->frame.origin;
    out->u = src->frame.u;
    out->v = src->frame.v;
    out->n = src->frame.n;
    out->zlo = src->zlo;
    out->zhi = src->zhi;
    mg_status st = polygonise(&src->shape, tol, &out->s, err);
    if (st)
        return st;
    /* box: profile box times the z range clipped to the stock box's extent along n */
    double zl = INFINITY, zh = -INFINITY;
    for (int k = 0; k < 8; k++) {
        mg_vec3 c = {k & 1 ? f->hi.x : f->lo.x, k & 2 ? f->hi.y : f->lo.y, k & 4 ? f->hi.z : f->lo.z};
        double z = mg_v3_dot(mg_v3_sub(c, out->o), out->n);
        zl = fmin(zl, z);
        zh = fmax(zh, z);
    }
    zl = fmax(zl, out->zlo);
    zh = fmin(zh, out->zhi);
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    for (size_t l = 0; l < out->s.n; l++)
        for (size_t i = 0; i < out->s.loops[l].n; i++) {
            x0 = fmin(x0, out->s.loops[l].v[i].x);
            x1 = fmax(x1, out->s.loops[l].v[i].x);
            y0 = fmin(y0, out->s.loops[l].v[i].y);
            y1 = fmax(y1, out->s.loops[l].v[i].y);
        }
    out->lo = (mg_vec3){INFINITY, INFINITY, INFINITY};
    out->hi = (mg_vec3){-INFINITY, -INFINITY, -INFINITY};
    if (out->s.n == 0 || !(zh >= zl))
        return MG_OK;
    for (int k = 0; k < 8; k++) {
        mg_vec3 c = pr_point(out, k & 1 ? x1 : x0, k & 2 ? y1 : y0, k & 4 ? zh : zl);
        out->lo = mg_v3_min(out->lo, c);
        out->hi = mg_v3_max(out->hi, c);
    }
    return MG_OK;
}

/* ---------------------------------------------------------------- one-sided sections */

typedef struct bound2 { double x0, y0, x1, y1; } bound2;

/* Parameters s where the line o + s d, moved by an infinitesimal step along w, crosses
 * the boundary of shape s: a profile vertex within FC_SIDE of the line counts as lying
 * behind the moved line, so an edge lying in the line is crossed only where the
 * profile's interior is on the w side. Pairs of the sorted crossings bound the inside. */
static size_t side_crossings(const mg_shape *s, mg_vec2 o, mg_vec2 d, mg_vec2 w, double *ts)
{
    size_t k = 0;
    double dd = mg_v2_dot(d, d);
    for (size_t l = 0; l < s->n; l++) {
        const mg_loop *lp = &s->loops[l];
        for (size_t i = 0; i < lp->n; i++) {
            mg_vec2 a = {lp->v[i].x, lp->v[i].y}, b = {lp->v[(i + 1) % lp->n].x, lp->v[(i + 1) % lp->n].y};
            double fa = mg_v2_dot(mg_v2_sub(a, o), w), fb = mg_v2_dot(mg_v2_sub(b, o), w);
            bool ca = fa > FC_SIDE, cb = fb > FC_SIDE;
            if (ca == cb)
                continue;
            mg_vec2 q;
            if (!ca && fa >= -FC_SIDE)
                q = a;
            else if (!cb && fb >= -FC_SIDE)
                q = b;
            else
                q = mg_v2_add(a, mg_v2_scale(mg_v2_sub(b, a), fa / (fa - fb)));
            ts[k++] = mg_v2_dot(mg_v2_sub(q, o), d) / dd;
        }
    }
    qsort(ts, k, sizeof *ts, cmp_d);
    return k;
}

static mg_status add_polygon(mg_shape *out, const mg_vec2 *q, size_t n, mg_error *err)
{
    mg_shape r;
    mg_status st = mg_shape_polygon(q, n, &r, err);
    for (size_t l = 0; l < r.n && !st; l++)
        st = mg_shape_add_loop(out, &r.loops[l], err);
    mg_shape_free(&r);
    return st;
}

/* The limit section of prism q in plane P (part frame) from the side `side` (+1: the
 * +N side), in P's (u, v) coordinates, inside the bound. */
static mg_status prism_side_section(const pprism *q, const mg_frame *P, const bound2 *bd, int side, mg_shape *out,
                                    mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (q->s.n == 0)
        return MG_OK;
    mg_vec3 od = mg_v3_sub(P->origin, q->o);
    double A[2][2] = {{mg_v3_dot(P->u, q->u), mg_v3_dot(P->v, q->u)}, {mg_v3_dot(P->u, q->v), mg_v3_dot(P->v, q->v)}};
    double b[2] = {mg_v3_dot(od, q->u), mg_v3_dot(od, q->v)};
    double c1 = mg_v3_dot(P->u, q->n), c2 = mg_v3_dot(P->v, q->n), c0 = mg_v3_dot(od, q->n);
    double cn = sqrt(c1 * c1 + c2 * c2);
    double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    if (cn <= FC_PAR) {
        /* P parallel to the profile: the profile where the level is inside the z range
         * (a floor or top in P counts on its own side) */
        double sig = side * mg_v3_dot(P->n, q->n);
        bool in;
        if (fabs(c0 - q->zlo) <= FC_SIDE)
            in = sig > 0;
        else if (fabs(c0 - q->zhi) <= FC_SIDE)
            in = sig < 0;
        else
            in = c0 > q->zlo && c0 < q->zhi;
        if (!in)
            return MG_OK;
        double Ai[2][2] = {{A[0][0], A[1][0]}, {A[0][1], A[1][1]}};
        mg_vec2 t = {-(Ai[0][0] * b[0] + Ai[0][1] * b[1]), -(Ai[1][0] * b[0] + Ai[1][1] * b[1])};
        return mg_shape_affine(&q->s, Ai, t, 0, out, err);
    }
    double ex = c1 / cn, ey = c2 / cn;
    double cx[4] = {bd->x0, bd->x1, bd->x1, bd->x0}, cy[4] = {bd->y0, bd->y0, bd->y1, bd->y1};
    double tb = 0, sb = 0;
    for (int k = 0; k < 4; k++) {
        tb = fmax(tb, fabs(cx[k] * ex + cy[k] * ey));
        sb = fmax(sb, fabs(-cx[k] * ey + cy[k] * ex));
    }
    tb += 1;
    sb += 1;
    mg_status st = MG_OK;
    if (fabs(det) <= FC_PAR) {
        /* the prism's axis lies in P: rectangles over the line's inside intervals */
        double pxv = -ey, pyv = ex;
        mg_vec2 D = {A[0][0] * pxv + A[0][1] * pyv, A[1][0] * pxv + A[1][1] * pyv};
        mg_vec2 w = {side * mg_v3_dot(P->n, q->u), side * mg_v3_dot(P->n, q->v)};
        double *ts = malloc((mg_shape_vertex_count(&q->s) + 1) * sizeof *ts);
        if (!ts)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        size_t k = side_crossings(&q->s, (mg_vec2){b[0], b[1]}, D, w, ts);
        double t0 = fmax((q->zlo - c0) / cn, -tb), t1 = fmin((q->zhi - c0) / cn, tb);
        for (size_t i = 0; i + 1 < k && !st && t1 > t0; i += 2) {
            double s0 = fmax(ts[i], -sb), s1 = fmin(ts[i + 1], sb);
            if (!(s1 - s0 > FC_SIDE))
                continue;
            mg_vec2 r[4] = {{s0 * pxv + t0 * ex, s0 * pyv + t0 * ey},
                            {s1 * pxv + t0 * ex, s1 * pyv + t0 * ey},
                            {s1 * pxv + t1 * ex, s1 * pyv + t1 * ey},
                            {s0 * pxv + t1 * ex, s0 * pyv + t1 * ey}};
            st = add_polygon(out, r, 4, err);
        }
        free(ts);
        if (!st && out->n > 1) {
            mg_shape u;
            st = mg_shape_from_loops(out->loops, out->n, &u, err);
            mg_shape_free(out);
            *out = u;
        }
        return st;
    }
    /* oblique: the affine pre-image of the profile in the strip zlo <= z <= zhi (no face
     * of the prism is parallel to P) */
    double Ai[2][2] = {{A[1][1] / det, -A[0][1] / det}, {-A[1][0] / det, A[0][0] / det}};
    mg_vec2 t = {-(Ai[0][0] * b[0] + Ai[0][1] * b[1]), -(Ai[1][0] * b[0] + Ai[1][1] * b[1])};
    mg_shape pre;
    st = mg_shape_affine(&q->s, Ai, t, 0, &pre, err);
    if (st)
        return st;
    /* strip: the bound box clipped by c1 x + c2 y + c0 in [zlo, zhi] */
    mg_vec2 pg[12], tmp[12];
    size_t n = 4;
    pg[0] = (mg_vec2){bd->x0, bd->y0};
    pg[1] = (mg_vec2){bd->x1, bd->y0};
    pg[2] = (mg_vec2){bd->x1, bd->y1};
    pg[3] = (mg_vec2){bd->x0, bd->y1};
    for (int h = 0; h < 2; h++) {
        double sg = h == 0 ? 1 : -1, lim = h == 0 ? q->zlo : q->zhi;
        if (!isfinite(lim))
            continue;
        size_t m = 0;
        for (size_t i = 0; i < n; i++) {
            mg_vec2 p0 = pg[i], p1 = pg[(i + 1) % n];
            double f0 = sg * (c1 * p0.x + c2 * p0.y + c0 - lim), f1 = sg * (c1 * p1.x + c2 * p1.y + c0 - lim);
            if (f0 >= 0)
                tmp[m++] = p0;
            if ((f0 >= 0) != (f1 >= 0))
                tmp[m++] = mg_v2_add(p0, mg_v2_scale(mg_v2_sub(p1, p0), f0 / (f0 - f1)));
        }
        n = m;
        memcpy(pg, tmp, n * sizeof *pg);
    }
    mg_shape strip = {0};
    if (n >= 3)
        st = mg_shape_polygon(pg, n, &strip, err);
    if (!st && strip.n > 0)
        st = mg_shape_boolean(&pre, &strip, MG_BOOL_INTERSECTION, out, err);
    mg_shape_free(&pre);
    mg_shape_free(&strip);
    return st;
}

static bool box_meets_plane(mg_vec3 lo, mg_vec3 hi, mg_vec3 N, double d)
{
    if (!(lo.x <= hi.x))
        return false;
    double mn = INFINITY, mx = -INFINITY;
    for (int k = 0; k < 8; k++) {
        double x = mg_v3_dot((mg_vec3){k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z}, N);
        mn = fmin(mn, x);
        mx = fmax(mx, x);
    }
    return d >= mn - 1e-7 && d <= mx + 1e-7;
}

/* The part's limit section in P from one side: stock minus the cuts. */
static mg_status part_side_section(const fctx *f, const mg_frame *P, const bound2 *bd, double d, int side,
                                   mg_shape *out, mg_error *err)
{
    mg_status st = prism_side_section(&f->pr[0], P, bd, side, out, err);
    for (size_t i = 1; i < f->npr && !st && out->n > 0; i++) {
        if (!box_meets_plane(f->pr[i].lo, f->pr[i].hi, P->n, d))
            continue;
        mg_shape cs;
        st = prism_side_section(&f->pr[i], P, bd, side, &cs, err);
        if (!st && cs.n > 0)
            st = mg_shape_boolean_into(out, &cs, MG_BOOL_DIFFERENCE, err);
        mg_shape_free(&cs);
    }
    return st;
}

/* ---------------------------------------------------------------- planes */

static bool plane_push(fplane **pl, size_t *n, size_t *cap, mg_vec3 N, double d)
{
    double len = mg_v3_len(N);
    if (!(len > 1e-12))
        return true;
    N = mg_v3_scale(N, 1 / len);
    d /= len;
    /* canonical sign: the first clearly non-zero component positive */
    double c = fabs(N.x) > 1e-9 ? N.x : (fabs(N.y) > 1e-9 ? N.y : N.z);
    if (c < 0) {
        N = mg_v3_scale(N, -1);
        d = -d;
    }
    for (size_t i = 0; i < *n; i++)
        if (mg_v3_dot((*pl)[i].N, N) > 1 - 1e-12 && fabs((*pl)[i].d - d) <= FC_SIDE)
            return true;
    if (*n == *cap) {
        size_t nc = *cap ? 2 * *cap : 64;
        fplane *np = realloc(*pl, nc * sizeof *np);
        if (!np)
            return false;
        *pl = np;
        *cap = nc;
    }
    (*pl)[(*n)++] = (fplane){N, d};
    return true;
}

/* The planes of every face of every prism that meet the stock box. */
static bool collect_planes(const fctx *f, fplane **pl, size_t *n)
{
    size_t cap = 0;
    *pl = NULL;
    *n = 0;
    bool ok = true;
    for (size_t i = 0; i < f->npr && ok; i++) {
        const pprism *q = &f->pr[i];
        if (!(q->lo.x <= q->hi.x))
            continue;
        double z[2] = {q->zlo, q->zhi};
        for (int k = 0; k < 2 && ok; k++)
            if (isfinite(z[k]))
                ok = plane_push(pl, n, &cap, q->n, mg_v3_dot(q->n, q->o) + z[k]);
        for (size_t l = 0; l < q->s.n && ok; l++) {
            const mg_loop *lp = &q->s.loops[l];
            for (size_t e = 0; e < lp->n && ok; e++) {
                mg_vertex a = lp->v[e], b = lp->v[(e + 1) % lp->n];
                mg_vec3 pa = pr_point(q, a.x, a.y, 0), pb = pr_point(q, b.x, b.y, 0);
                mg_vec3 N = mg_v3_cross(mg_v3_sub(pb, pa), q->n);
                ok = plane_push(pl, n, &cap, N, mg_v3_dot(N, pa));
            }
        }
    }
    /* drop planes that miss the stock box or that no cut and no stock face can touch */
    size_t m = 0;
    for (size_t i = 0; ok && i < *n; i++)
        if (box_meets_plane(f->lo, f->hi, (*pl)[i].N, (*pl)[i].d))
            (*pl)[m++] = (*pl)[i];
    *n = m;
    return ok;
}

/* ---------------------------------------------------------------- welding */

static uint64_t cell_key(double x) { return (uint64_t)(int64_t)floor(x / (4 * FC_WELD)); }

static size_t cell_hash(uint64_t a, uint64_t b, uint64_t c, size_t n)
{
    uint64_t h = a * 0x9E3779B97F4A7C15ull ^ b * 0xC2B2AE3D27D4EB4Full ^ c * 0x165667B19E3779F9ull;
    return (size_t)(h ^ (h >> 29)) & (n - 1);
}

static uint32_t weld(fctx *f, mg_vec3 q)
{
    mg_mesh *m = f->c.m;
    uint64_t kx = cell_key(q.x), ky = cell_key(q.y), kz = cell_key(q.z);
    for (int dx = -1; dx <= 1; dx++)
        for (int dy = -1; dy <= 1; dy++)
            for (int dz = -1; dz <= 1; dz++) {
                size_t h = cell_hash(kx + (uint64_t)dx, ky + (uint64_t)dy, kz + (uint64_t)dz, f->nhead);
                for (size_t i = f->head[h]; i != SIZE_MAX; i = f->next[i]) {
                    const double *v = m->v + 3 * i;
                    if (fabs(v[0] - q.x) <= FC_WELD && fabs(v[1] - q.y) <= FC_WELD && fabs(v[2] - q.z) <= FC_WELD)
                        return (uint32_t)i;
                }
            }
    if (m->nv == m->capv) {
        size_t nc = m->capv ? 2 * m->capv : 1024;
        double *nv = realloc(m->v, 3 * nc * sizeof *nv);
        size_t *nn = realloc(f->next, nc * sizeof *nn);
        if (nv)
            m->v = nv;
        if (nn)
            f->next = nn;
        if (!nv || !nn) {
            f->c.oom = true;
            return 0;
        }
        m->capv = nc;
    }
    size_t i = m->nv++;
    m->v[3 * i] = q.x;
    m->v[3 * i + 1] = q.y;
    m->v[3 * i + 2] = q.z;
    size_t h = cell_hash(kx, ky, kz, f->nhead);
    f->next[i] = f->head[h];
    f->head[h] = i;
    return (uint32_t)i;
}

/* Triangulate face shape s of plane P (outward +N unless flip). */
static bool face(fctx *f, const mg_frame *P, const mg_shape *s, bool flip)
{
    poly *Q = calloc(s->n ? s->n : 1, sizeof *Q);
    if (!Q) {
        f->c.oom = true;
        return false;
    }
    size_t nq = 0;
    bool ok = true;
    for (size_t l = 0; l < s->n && ok; l++) {
        const mg_loop *lp = &s->loops[l];
        double A2 = 0;
        for (size_t i = 0; i < lp->n; i++)
            A2 += lp->v[i].x * lp->v[(i + 1) % lp->n].y - lp->v[(i + 1) % lp->n].x * lp->v[i].y;
        if (fabs(0.5 * A2) < FC_SLIVER)
            continue;
        poly *q = &Q[nq++];
        q->a = malloc(lp->n * sizeof *q->a);
        q->parent = -1;
        q->area = 0.5 * A2;
        if (!q->a) {
            f->c.oom = true;
            ok = false;
            break;
        }
        for (size_t i = 0; i < lp->n; i++) {
            mg_vec2 p2 = {lp->v[i].x, lp->v[i].y};
            mg_vec3 w = mg_v3_add(P->origin, mg_v3_add(mg_v3_scale(P->u, p2.x), mg_v3_scale(P->v, p2.y)));
            uint32_t id = weld(f, w);
            if (q->n > 0 && q->a[q->n - 1].vid == id)
                continue;
            q->a[q->n++] = (tpt){0, id, p2};
        }
        if (q->n > 1 && q->a[0].vid == q->a[q->n - 1].vid)
            q->n--;
    }
    ok = ok && !f->c.oom && solid_cap_polys(&f->c, Q, nq, flip);
    for (size_t l = 0; l < nq; l++)
        free(Q[l].a);
    free(Q);
    return ok;
}

/* ---------------------------------------------------------------- T-junctions */

typedef struct hedge { uint64_t key; size_t tri; } hedge;

static int hedge_cmp(const void *a, const void *b)
{
    uint64_t x = ((const hedge *)a)->key, y = ((const hedge *)b)->key;
    return (x > y) - (x < y);
}

static uint64_t ekey(uint32_t a, uint32_t b) { return (uint64_t)a << 32 | b; }

static bool has_edge(const hedge *h, size_t n, uint64_t key)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (h[mid].key < key)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < n && h[lo].key == key;
}

typedef struct tsplit { double t; uint32_t v; } tsplit;
static int tsplit_cmp(const void *a, const void *b)
{
    double x = ((const tsplit *)a)->t, y = ((const tsplit *)b)->t;
    return (x > y) - (x < y);
}

/* One pass: every triangle edge without a twin that has welded vertices inside it is
 * split (one edge per triangle per pass). Returns the number of splits, SIZE_MAX on OOM. */
static size_t split_pass(fctx *f)
{
    mg_mesh *m = f->c.m;
    size_t nt = m->nt, nb = 0, splits = 0;
    hedge *h = malloc((3 * nt + 1) * sizeof *h);
    uint32_t *bv = malloc((3 * nt + 1) * sizeof *bv);
    size_t *be = malloc((3 * nt + 1) * sizeof *be);
    tsplit *ts = NULL;
    bool *mark = calloc(m->nv + 1, sizeof *mark);
    if (!h || !bv || !be || !mark) {
        free(h), free(bv), free(be), free(mark);
        return SIZE_MAX;
    }
    for (size_t t = 0; t < nt; t++)
        for (int k = 0; k < 3; k++)
            h[3 * t + (size_t)k] = (hedge){ekey(m->t[3 * t + (size_t)k], m->t[3 * t + (size_t)(k + 1) % 3]), t};
    qsort(h, 3 * nt, sizeof *h, hedge_cmp);
    size_t nbv = 0;
    for (size_t i = 0; i < 3 * nt; i++) {
        uint32_t a = (uint32_t)(h[i].key >> 32), b = (uint32_t)h[i].key;
        if (has_edge(h, 3 * nt, ekey(b, a)))
            continue;
        be[nb++] = i;
        if (!mark[a])
            bv[nbv++] = a, mark[a] = true;
        if (!mark[b])
            bv[nbv++] = b, mark[b] = true;
    }
    ts = malloc((nbv + 1) * sizeof *ts);
    bool *done = calloc(nt + 1, sizeof *done);
    for (size_t e = 0; ts && done && e < nb; e++) {
        uint32_t a = (uint32_t)(h[be[e]].key >> 32), b = (uint32_t)h[be[e]].key;
        size_t t = h[be[e]].tri;
        if (done[t])
            continue;
        mg_vec3 A = {m->v[3 * a], m->v[3 * a + 1], m->v[3 * a + 2]}, B = {m->v[3 * b], m->v[3 * b + 1], m->v[3 * b + 2]};
        mg_vec3 d = mg_v3_sub(B, A);
        double L2 = mg_v3_dot(d, d), L = sqrt(L2);
        size_t k = 0;
        for (size_t i = 0; i < nbv; i++) {
            uint32_t v = bv[i];
            if (v == a || v == b)
                continue;
            mg_vec3 V = {m->v[3 * v], m->v[3 * v + 1], m->v[3 * v + 2]};
            mg_vec3 q = mg_v3_sub(V, A);
            double s = mg_v3_dot(q, d) / L2;
            if (s * L <= FC_WELD || (1 - s) * L <= FC_WELD)
                continue;
            if (mg_v3_len(mg_v3_sub(q, mg_v3_scale(d, s))) > FC_WELD)
                continue;
            ts[k++] = (tsplit){s, v};
        }
        if (k == 0)
            continue;
        qsort(ts, k, sizeof *ts, tsplit_cmp);
        /* the third vertex of t */
        uint32_t c = 0;
        for (int j = 0; j < 3; j++) {
            uint32_t x = m->t[3 * t + (size_t)j];
            if (x != a && x != b)
                c = x;
        }
        done[t] = true;
        splits++;
        /* t becomes (a, v1, c); the rest appended */
        uint32_t prev = a;
        for (size_t i = 0; i <= k && !f->c.oom; i++) {
            uint32_t nx = i < k ? ts[i].v : b;
            if (i == 0) {
                m->t[3 * t] = a;
                m->t[3 * t + 1] = nx;
                m->t[3 * t + 2] = c;
            } else {
                solid_add_tri(&f->c, prev, nx, c);
            }
            prev = nx;
        }
    }
    bool oom = !ts || !done || f->c.oom;
    free(h), free(bv), free(be), free(mark), free(ts), free(done);
    return oom ? SIZE_MAX : splits;
}

/* Drop triangles of (near) zero area: three points on a line, from faces meeting at a
 * grazing angle. The edges they leave are split like T-junctions. */
static void drop_flat(mg_mesh *m)
{
    size_t k = 0;
    for (size_t t = 0; t < m->nt; t++) {
        const uint32_t *x = m->t + 3 * t;
        mg_vec3 p[3];
        for (int i = 0; i < 3; i++)
            p[i] = (mg_vec3){m->v[3 * x[i]], m->v[3 * x[i] + 1], m->v[3 * x[i] + 2]};
        if (!(mg_v3_len(mg_v3_cross(mg_v3_sub(p[1], p[0]), mg_v3_sub(p[2], p[0]))) > 1e-11))
            continue;
        memmove(m->t + 3 * k++, x, 3 * sizeof *x);
    }
    m->nt = k;
}

/* ---------------------------------------------------------------- driver */

static mg_status part_faces(fctx *f, const fplane *pl, size_t npl, bool *bad, mg_error *err)
{
    mg_status st = MG_OK;
    for (size_t i = 0; i < npl && !st && !*bad && !f->c.oom; i++) {
        mg_frame P;
        st = mg_frame_from_normal(mg_v3_scale(pl[i].N, pl[i].d), pl[i].N, &P, err);
        if (st)
            break;
        if (mg_v3_dot(mg_v3_cross(P.u, P.v), P.n) < 0) {
            mg_vec3 t = P.u;
            P.u = P.v;
            P.v = t;
        }
        bound2 bd = {INFINITY, INFINITY, -INFINITY, -INFINITY};
        for (int k = 0; k < 8; k++) {
            mg_vec3 c = {k & 1 ? f->hi.x : f->lo.x, k & 2 ? f->hi.y : f->lo.y, k & 4 ? f->hi.z : f->lo.z};
            mg_vec3 dd = mg_v3_sub(c, P.origin);
            double x = mg_v3_dot(dd, P.u), y = mg_v3_dot(dd, P.v);
            bd = (bound2){fmin(bd.x0, x), fmin(bd.y0, y), fmax(bd.x1, x), fmax(bd.y1, y)};
        }
        bd = (bound2){bd.x0 - 1, bd.y0 - 1, bd.x1 + 1, bd.y1 + 1};
        mg_shape Sp = {0}, Sm = {0}, F = {0};
        st = part_side_section(f, &P, &bd, pl[i].d, +1, &Sp, err);
        if (!st)
            st = part_side_section(f, &P, &bd, pl[i].d, -1, &Sm, err);
        if (!st && Sm.n > 0) {
            st = Sp.n ? mg_shape_boolean(&Sm, &Sp, MG_BOOL_DIFFERENCE, &F, err) : mg_shape_copy(&F, &Sm, err);
            if (!st && !face(f, &P, &F, false))
                *bad = true;
            mg_shape_free(&F);
        }
        if (!st && Sp.n > 0 && !*bad) {
            st = Sm.n ? mg_shape_boolean(&Sp, &Sm, MG_BOOL_DIFFERENCE, &F, err) : mg_shape_copy(&F, &Sp, err);
            if (!st && !face(f, &P, &F, true))
                *bad = true;
            mg_shape_free(&F);
        }
        mg_shape_free(&Sp);
        mg_shape_free(&Sm);
    }
    return st;
}

mg_status solid_faces_mesh(const mg_eval_part *p, double tol, mg_mesh *out, bool *done, mg_error *err)
{
    *done = false;
    fctx f = {.c = {.p = p, .tol = tol, .m = out}, .lo = p->lo, .hi = p->hi};
    f.npr = 1 + p->ncuts;
    f.pr = calloc(f.npr, sizeof *f.pr);
    f.nhead = 1u << 16;
    f.head = malloc(f.nhead * sizeof *f.head);
    if (!f.pr || !f.head) {
        free(f.pr), free(f.head);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    for (size_t i = 0; i < f.nhead; i++)
        f.head[i] = SIZE_MAX;
    mg_status st = make_prism(&f, &p->stock, tol, &f.pr[0], err);
    for (size_t i = 0; i < p->ncuts && !st; i++)
        st = make_prism(&f, &p->cuts[i], tol, &f.pr[1 + i], err);
    fplane *pl = NULL;
    size_t npl = 0;
    bool bad = false;
    if (!st && !collect_planes(&f, &pl, &npl))
        f.c.oom = true;
    if (!st && !f.c.oom)
        st = part_faces(&f, pl, npl, &bad, err);
    if (!st && !bad && !f.c.oom)
        drop_flat(out);
    for (int pass = 0; pass < 32 && !st && !bad && !f.c.oom; pass++) {
        size_t k = split_pass(&f);
        if (k == SIZE_MAX)
            f.c.oom = true;
        if (k == 0 || k == SIZE_MAX)
            break;
    }
    if (!st && f.c.oom)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t i = 0; i < f.npr; i++)
        mg_shape_free(&f.pr[i].s);
    free(f.pr);
    free(f.head);
    free(f.next);
    free(pl);
    if (!st && !bad)
        *done = true;
    return st;
}
