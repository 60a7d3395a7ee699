/* Exact meshes of layered parts: parts whose every cut is parallel to one axis A along
 * which the stock is a prism too (most joints: cuts from +z and -z into a box).
 *
 * Such a part is a stack of extrusions: between consecutive event heights (stock ends,
 * cut floors and tops along A) its section perpendicular to A is one constant 2D shape
 * S_k, taken exactly from the evaluator (mg_eval_part_section). The surface is
 *  - walls: every boundary element (segment or arc) of S_k extruded over slab k;
 *  - caps at level k: S_{k-1} \ S_k facing +A and S_k \ S_{k-1} facing -A (exact 2D
 *    booleans), triangulated by ear clipping with holes bridged.
 * Arcs are tessellated on one angular grid per circle and level (angles 2 pi i / N, N
 * from the chord tolerance), every vertex of the four shapes meeting at a level is
 * inserted into every element it lies on, so the polylines of walls and caps that meet
 * at a level share their vertices: the mesh is closed without T-junctions. Planar faces
 * are exact, vertices lie on the exact surface, walls of arcs are chords of it. */
#include "solid_internal.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define WTOL 1e-7 /* mm: two level points closer than this are one vertex */

typedef struct circ { mg_vec2 c; double r; size_t N; uint32_t *vid; } circ;

/* The points of one level: the vertices of the shapes meeting there, and the circles of
 * their arcs. Vertex ids are given on first use. */
typedef struct level {
    double h;
    mg_vec2 *sp;
    uint32_t *sid;
    size_t nsp, capsp;
    circ *ci;
    size_t nci, capci;
} level;

typedef struct tlist { tpt *a; size_t n, cap; } tlist;

static void tl_push(lctx *c, tlist *l, double t, uint32_t vid, mg_vec2 p)
{
    if (l->n == l->cap) {
        size_t nc = l->cap ? 2 * l->cap : 16;
        tpt *na = realloc(l->a, nc * sizeof *na);
        if (!na) {
            c->oom = true;
            return;
        }
        l->a = na;
        l->cap = nc;
    }
    l->a[l->n++] = (tpt){t, vid, p};
}

static uint32_t new_vertex(lctx *c, const level *L, mg_vec2 p)
{
    mg_mesh *m = c->m;
    if (m->nv == m->capv) {
        size_t nc = m->capv ? 2 * m->capv : 1024;
        double *nv = realloc(m->v, 3 * nc * sizeof *nv);
        if (!nv) {
            c->oom = true;
            return 0;
        }
        m->v = nv;
        m->capv = nc;
    }
    mg_vec3 q = mg_v3_add(mg_v3_add(mg_v3_scale(c->u, p.x), mg_v3_scale(c->v, p.y)), mg_v3_scale(c->A, L->h));
    m->v[3 * m->nv] = q.x;
    m->v[3 * m->nv + 1] = q.y;
    m->v[3 * m->nv + 2] = q.z;
    return (uint32_t)m->nv++;
}

void solid_add_tri(lctx *c, uint32_t a, uint32_t b, uint32_t d)
{
    mg_mesh *m = c->m;
    if (a == b || b == d || a == d)
        return;
    if (m->nt == m->capt) {
        size_t nc = m->capt ? 2 * m->capt : 1024;
        uint32_t *nt = realloc(m->t, 3 * nc * sizeof *nt);
        if (!nt) {
            c->oom = true;
            return;
        }
        m->t = nt;
        m->capt = nc;
    }
    m->t[3 * m->nt] = a;
    m->t[3 * m->nt + 1] = b;
    m->t[3 * m->nt + 2] = d;
    m->nt++;
}

/* ---------------------------------------------------------------- level points */

static void level_add_point(lctx *c, level *L, mg_vec2 p)
{
    for (size_t i = 0; i < L->nsp; i++)
        if (fabs(L->sp[i].x - p.x) <= WTOL && fabs(L->sp[i].y - p.y) <= WTOL)
            return;
    if (L->nsp == L->capsp) {
        size_t nc = L->capsp ? 2 * L->capsp : 64;
        mg_vec2 *np = realloc(L->sp, nc * sizeof *np);
        uint32_t *ni = realloc(L->sid, nc * sizeof *ni);
        if (np)
            L->sp = np;
        if (ni)
            L->sid = ni;
        if (!np || !ni) {
            c->oom = true;
            return;
        }
        L->capsp = nc;
    }
    L->sp[L->nsp] = p;
    L->sid[L->nsp++] = UINT32_MAX;
}

static void level_add_shape(lctx *c, level *L, const mg_shape *s)
{
    for (size_t l = 0; l < s->n; l++)
        for (size_t i = 0; i < s->loops[l].n; i++)
            level_add_point(c, L, (mg_vec2){s->loops[l].v[i].x, s->loops[l].v[i].y});
}

static uint32_t special_vid(lctx *c, level *L, size_t i)
{
    if (L->sid[i] == UINT32_MAX)
        L->sid[i] = new_vertex(c, L, L->sp[i]);
    return L->sid[i];
}

static circ *level_circle(lctx *c, level *L, mg_vec2 ctr, double r)
{
    for (size_t i = 0; i < L->nci; i++) {
        circ *q = &L->ci[i];
        if (fabs(q->r - r) <= 1e-6 && fabs(q->c.x - ctr.x) <= 1e-6 && fabs(q->c.y - ctr.y) <= 1e-6)
            return q;
    }
    if (L->nci == L->capci) {
        size_t nc = L->capci ? 2 * L->capci : 16;
        circ *ncirc = realloc(L->ci, nc * sizeof *ncirc);
        if (!ncirc) {
            c->oom = true;
            return NULL;
        }
        L->ci = ncirc;
        L->capci = nc;
    }
    /* chord sagitta r (1 - cos(dt / 2)) <= 0.6 tol: room for the longer chords next to
     * the level's vertices (see tess_arc) */
    double x = 1 - 0.6 * c->tol / r;
    double dt = x > -1 ? 2 * acos(x) : MG_PI;
    size_t N = (size_t)ceil(2 * MG_PI / fmin(dt, MG_PI / 4));
    if (N > 1u << 20)
        N = 1u << 20;
    uint32_t *vid = malloc(N * sizeof *vid);
    if (!vid) {
        c->oom = true;
        return NULL;
    }
    for (size_t i = 0; i < N; i++)
        vid[i] = UINT32_MAX;
    L->ci[L->nci] = (circ){ctr, r, N, vid};
    return &L->ci[L->nci++];
}

static void level_free(level *L)
{
    free(L->sp);
    free(L->sid);
    for (size_t i = 0; i < L->nci; i++)
        free(L->ci[i].vid);
    free(L->ci);
    memset(L, 0, sizeof *L);
}

/* ---------------------------------------------------------------- tessellation */

static int tpt_cmp(const void *a, const void *b)
{
    double x = ((const tpt *)a)->t, y = ((const tpt *)b)->t;
    return (x > y) - (x < y);
}

/* sort by parameter and drop repeated vertices */
static void tl_finish(tlist *l)
{
    qsort(l->a, l->n, sizeof *l->a, tpt_cmp);
    size_t k = 0;
    for (size_t i = 0; i < l->n; i++)
        if (k == 0 || l->a[k - 1].vid != l->a[i].vid)
            l->a[k++] = l->a[i];
    l->n = k;
}

static void tess_segment(lctx *c, level *L, mg_vec2 a, mg_vec2 b, tlist *out)
{
    mg_vec2 d = mg_v2_sub(b, a);
    double len2 = mg_v2_dot(d, d), len = sqrt(len2);
    for (size_t i = 0; i < L->nsp; i++) {
        mg_vec2 q = mg_v2_sub(L->sp[i], a);
        double t = mg_v2_dot(q, d) / len2;
        if (t * len < -WTOL || (t - 1) * len > WTOL)
            continue;
        if (fabs(mg_v2_cross(d, q)) / len > WTOL)
            continue;
        tl_push(c, out, t, special_vid(c, L, i), L->sp[i]);
    }
    tl_finish(out);
}

/* angle of point q about the arc's centre from the arc's start, in the sweep's sense, in
 * [0, 2 pi); a value just below 2 pi (a point a hair before the start) is returned as a
 * small negative angle */
static double arc_rel(const mg_arc *arc, mg_vec2 q)
{
    double ang = atan2(q.y - arc->c.y, q.x - arc->c.x);
    double rel = arc->sweep >= 0 ? ang - arc->a0 : arc->a0 - ang;
    rel = fmod(rel, 2 * MG_PI);
    if (rel < 0)
        rel += 2 * MG_PI;
    if (rel > 2 * MG_PI - 1e-6 && rel > fabs(arc->sweep))
        rel -= 2 * MG_PI;
    return rel;
}

static void tess_arc(lctx *c, level *L, const mg_arc *arc, tlist *out)
{
    double sw = fabs(arc->sweep), angtol = WTOL / arc->r;
    for (size_t i = 0; i < L->nsp; i++) {
        mg_vec2 q = L->sp[i];
        if (fabs(hypot(q.x - arc->c.x, q.y - arc->c.y) - arc->r) > WTOL)
            continue;
        double rel = arc_rel(arc, q);
        if (rel < -angtol || rel > sw + angtol)
            continue;
        tl_push(c, out, rel / sw, special_vid(c, L, i), q);
    }
    circ *C = level_circle(c, L, arc->c, arc->r);
    if (!C || c->oom)
        return;
    /* grid points strictly inside the sweep, not within a quarter step of a level
     * vertex on this circle (the same rule at every element of this level, so walls
     * and caps agree) */
    double step = 2 * MG_PI / (double)C->N, gap = 0.25 * step;
    for (size_t g = 0; g < C->N; g++) {
        double ang = step * (double)g;
        mg_vec2 q = {C->c.x + C->r * cos(ang), C->c.y + C->r * sin(ang)};
        double rel = arc_rel(arc, q);
        if (!(rel > 0 && rel < sw))
            continue;
        bool near = false;
        for (size_t i = 0; i < L->nsp && !near; i++) {
            mg_vec2 s = L->sp[i];
            if (fabs(hypot(s.x - C->c.x, s.y - C->c.y) - C->r) > WTOL)
                continue;
            double da = fabs(remainder(atan2(s.y - C->c.y, s.x - C->c.x) - ang, 2 * MG_PI));
            near = da < gap;
        }
        if (near)
            continue;
        if (C->vid[g] == UINT32_MAX) {
            /* on the radius that gives a full step's chord triangle the sector's area,
             * r sqrt(dt / sin dt): the faces stay within 2/3 of the sagitta of the
             * surface and the volume error of chords (which would all lie on one side)
             * nearly cancels */
            double rr = C->r * sqrt(step / sin(step));
            C->vid[g] = new_vertex(c, L, (mg_vec2){C->c.x + rr * cos(ang), C->c.y + rr * sin(ang)});
        }
        tl_push(c, out, rel / sw, C->vid[g], q);
    }
    tl_finish(out);
}

/* Element i of loop lp at level L: its points in order from v[i] to v[i + 1]. */
static void tess_element(lctx *c, level *L, const mg_loop *lp, size_t i, tlist *out)
{
    out->n = 0;
    mg_vertex a = lp->v[i], b = lp->v[(i + 1) % lp->n];
    mg_arc arc;
    if (a.bulge != 0 && mg_seg_arc(a, b, &arc))
        tess_arc(c, L, &arc, out);
    else
        tess_segment(c, L, (mg_vec2){a.x, a.y}, (mg_vec2){b.x, b.y}, out);
}

/* ---------------------------------------------------------------- walls */

/* Zip the element's polyline at the bottom level with the one at the top level (both
 * run from the element's start to its end; material on the left). */
static void zip(lctx *c, const tlist *B, const tlist *T)
{
    size_t i = 0, j = 0;
    while (i + 1 < B->n || j + 1 < T->n) {
        bool adv_b = j + 1 >= T->n || (i + 1 < B->n && B->a[i + 1].t <= T->a[j + 1].t);
        if (adv_b) {
            solid_add_tri(c, B->a[i].vid, B->a[i + 1].vid, T->a[j].vid);
            i++;
        } else {
            solid_add_tri(c, B->a[i].vid, T->a[j + 1].vid, T->a[j].vid);
            j++;
        }
    }
}

static void walls(lctx *c, const mg_shape *S, level *lo, level *hi, bool *bad)
{
    tlist B = {0}, T = {0};
    for (size_t l = 0; l < S->n && !c->oom; l++)
        for (size_t i = 0; i < S->loops[l].n && !c->oom; i++) {
            tess_element(c, lo, &S->loops[l], i, &B);
            tess_element(c, hi, &S->loops[l], i, &T);
            if (B.n < 2 || T.n < 2 || B.a[0].vid == B.a[B.n - 1].vid) {
                *bad = true;
                continue;
            }
            zip(c, &B, &T);
        }
    free(B.a);
    free(T.a);
}

/* ---------------------------------------------------------------- caps */

static void loop_polygon(lctx *c, level *L, const mg_loop *lp, poly *out)
{
    tlist e = {0};
    memset(out, 0, sizeof *out);
    for (size_t i = 0; i < lp->n && !c->oom; i++) {
        tess_element(c, L, lp, i, &e);
        for (size_t k = 0; k + 1 < e.n; k++) {
            tlist tmp = {out->a, out->n, out->cap};
            tl_push(c, &tmp, 0, e.a[k].vid, e.a[k].p);
            out->a = tmp.a;
            out->n = tmp.n;
            out->cap = tmp.cap;
        }
    }
    free(e.a);
    double A2 = 0;
    for (size_t i = 0; i < out->n; i++)
        A2 += mg_v2_cross(out->a[i].p, out->a[(i + 1) % out->n].p);
    out->area = 0.5 * A2;
    out->parent = -1;
}

static bool point_in_poly(const poly *P, mg_vec2 q)
{
    bool in = false;
    for (size_t i = 0, j = P->n - 1; i < P->n; j = i++) {
        mg_vec2 a = P->a[i].p, b = P->a[j].p;
        if ((a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) * (b.x - a.x) / (b.y - a.y))
            in = !in;
    }
    return in;
}

static bool shares_vid(const poly *P, uint32_t vid)
{
    for (size_t i = 0; i < P->n; i++)
        if (P->a[i].vid == vid)
            return true;
    return false;
}

/* proper crossing of segments ab and cd (touching at end points does not count) */
static bool seg_cross(mg_vec2 a, mg_vec2 b, mg_vec2 c, mg_vec2 d)
{
    double d1 = mg_v2_cross(mg_v2_sub(b, a), mg_v2_sub(c, a)), d2 = mg_v2_cross(mg_v2_sub(b, a), mg_v2_sub(d, a));
    double d3 = mg_v2_cross(mg_v2_sub(d, c), mg_v2_sub(a, c)), d4 = mg_v2_cross(mg_v2_sub(d, c), mg_v2_sub(b, c));
    const double e = 1e-14;
    if (((d1 > e && d2 < -e) || (d1 < -e && d2 > e)) && ((d3 > e && d4 < -e) || (d3 < -e && d4 > e)))
        return true;
    /* a vertex of cd on the open segment ab (or the reverse) blocks too */
    double lab = mg_v2_len(mg_v2_sub(b, a)), lcd = mg_v2_len(mg_v2_sub(d, c));
    mg_vec2 pts[4] = {c, d, a, b};
    for (int k = 0; k < 4; k++) {
        mg_vec2 s0 = k < 2 ? a : c, s1 = k < 2 ? b : d;
        double L = k < 2 ? lab : lcd;
        mg_vec2 q = pts[k];
        double t = mg_v2_dot(mg_v2_sub(q, s0), mg_v2_sub(s1, s0)) / (L * L);
        double dist = fabs(mg_v2_cross(mg_v2_sub(s1, s0), mg_v2_sub(q, s0))) / L;
        if (dist < 1e-9 && t * L > 1e-9 && (1 - t) * L > 1e-9)
            return true;
    }
    return false;
}

/* is direction d inside the material wedge at vertex k of P (material on the left)? */
static bool in_wedge(const poly *P, size_t k, mg_vec2 d)
{
    mg_vec2 V = P->a[k].p, a = mg_v2_sub(P->a[(k + P->n - 1) % P->n].p, V), b = mg_v2_sub(P->a[(k + 1) % P->n].p, V);
    if (mg_v2_cross(b, a) >= 0)
        return mg_v2_cross(b, d) > 0 && mg_v2_cross(d, a) > 0;
    return !(mg_v2_cross(a, d) >= 0 && mg_v2_cross(d, b) >= 0);
}

static bool bridge_ok(const poly *outer, size_t io, const poly *H, size_t ih, const poly *holes, size_t nh)
{
    mg_vec2 a = outer->a[io].p, b = H->a[ih].p;
    if (mg_v2_len(mg_v2_sub(a, b)) < 1e-9)
        return false;
    if (!in_wedge(outer, io, mg_v2_sub(b, a)) || !in_wedge(H, ih, mg_v2_sub(a, b)))
        return false;
    for (size_t q = 0; q <= nh + 1; q++) {
        const poly *P = q == 0 ? outer : (q == 1 ? H : &holes[q - 2]);
        for (size_t i = 0; i < P->n; i++) {
            mg_vec2 c = P->a[i].p, d = P->a[(i + 1) % P->n].p;
            if (seg_cross(a, b, c, d))
                return false;
        }
    }
    return true;
}

typedef struct cand { double d; size_t io, ih; } cand;
static int cand_cmp(const void *x, const void *y)
{
    double a = ((const cand *)x)->d, b = ((const cand *)y)->d;
    return (a > b) - (a < b);
}

/* Splice hole H into outer through a visible pair of vertices. */
static bool bridge(lctx *c, poly *outer, const poly *H, const poly *holes, size_t nh)
{
    size_t nc = outer->n * H->n;
    cand *cs = malloc((nc ? nc : 1) * sizeof *cs);
    if (!cs) {
        c->oom = true;
        return false;
    }
    size_t m = 0;
    for (size_t i = 0; i < outer->n; i++)
        for (size_t k = 0; k < H->n; k++)
            cs[m++] = (cand){mg_v2_len(mg_v2_sub(outer->a[i].p, H->a[k].p)), i, k};
    qsort(cs, m, sizeof *cs, cand_cmp);
    bool found = false;
    size_t io = 0, ih = 0;
    for (size_t q = 0; q < m && !found; q++)
        if (bridge_ok(outer, cs[q].io, H, cs[q].ih, holes, nh)) {
            found = true;
            io = cs[q].io;
            ih = cs[q].ih;
        }
    free(cs);
    if (!found)
        return false;
    size_t n = outer->n + H->n + 2;
    tpt *na = malloc(n * sizeof *na);
    if (!na) {
        c->oom = true;
        return false;
    }
    size_t k = 0;
    for (size_t i = 0; i <= io; i++)
        na[k++] = outer->a[i];
    for (size_t i = 0; i <= H->n; i++)
        na[k++] = H->a[(ih + i) % H->n];
    for (size_t i = io; i < outer->n; i++)
        na[k++] = outer->a[i];
    free(outer->a);
    outer->a = na;
    outer->n = outer->cap = k;
    return true;
}

static double tri2(mg_vec2 a, mg_vec2 b, mg_vec2 d) { return mg_v2_cross(mg_v2_sub(b, a), mg_v2_sub(d, a)); }

/* Ear clipping of a counter-clockwise polygon (holes bridged in). flip: emit reversed. */
static bool ear_clip(lctx *c, const poly *P, bool flip)
{
    size_t n = P->n;
    if (n < 3)
        return n == 0;
    size_t *nx = malloc(n * sizeof *nx), *pv = malloc(n * sizeof *pv);
    if (!nx || !pv) {
        free(nx), free(pv);
        c->oom = true;
        return false;
    }
    for (size_t i = 0; i < n; i++) {
        nx[i] = (i + 1) % n;
        pv[i] = (i + n - 1) % n;
    }
    size_t cur = 0, left = n, since = 0;
    bool ok = true;
    while (left > 3) {
        size_t a = pv[cur], b = nx[cur];
        mg_vec2 A = P->a[a].p, B = P->a[cur].p, C = P->a[b].p;
        bool ear = tri2(A, B, C) > 1e-12;
        for (size_t k = nx[b]; ear && k != a; k = nx[k]) {
            uint32_t id = P->a[k].vid;
            if (id == P->a[a].vid || id == P->a[cur].vid || id == P->a[b].vid)
                continue;
            mg_vec2 Q = P->a[k].p;
            /* only reflex (or flat) vertices can lie in an ear */
            if (tri2(P->a[pv[k]].p, Q, P->a[nx[k]].p) > 1e-12)
                continue;
            if (tri2(A, B, Q) >= -1e-12 && tri2(B, C, Q) >= -1e-12 && tri2(C, A, Q) >= -1e-12)
                ear = false;
        }
        if (ear) {
            if (flip)
                solid_add_tri(c, P->a[b].vid, P->a[cur].vid, P->a[a].vid);
            else
                solid_add_tri(c, P->a[a].vid, P->a[cur].vid, P->a[b].vid);
            nx[a] = b;
            pv[b] = a;
            left--;
            cur = a;
            since = 0;
        } else {
            cur = nx[cur];
            if (++since > left) {
                ok = false;
                break;
            }
        }
    }
    if (ok) {
        size_t a = pv[cur], b = nx[cur];
        if (tri2(P->a[a].p, P->a[cur].p, P->a[b].p) > 1e-12) {
            if (flip)
                solid_add_tri(c, P->a[b].vid, P->a[cur].vid, P->a[a].vid);
            else
                solid_add_tri(c, P->a[a].vid, P->a[cur].vid, P->a[b].vid);
        } else {
            ok = false;
        }
    }
    free(nx);
    free(pv);
    return ok;
}

/* Triangulate the loops P[0..n) of one planar face (outer loops counter-clockwise, holes
 * clockwise, 2D points with vertex ids): holes bridged into their outer loop, then ear
 * clipping. flip: emit reversed. */
bool solid_cap_polys(lctx *c, poly *P, size_t n, bool flip)
{
    bool ok = !c->oom;
    /* parent of each hole: the smallest outer loop holding one of its free vertices */
    for (size_t h = 0; h < n && ok; h++) {
        if (P[h].area >= 0)
            continue;
        double best = INFINITY;
        for (size_t o = 0; o < n; o++) {
            if (P[o].area <= 0 || P[o].area >= best)
                continue;
            for (size_t k = 0; k < P[h].n; k++) {
                if (shares_vid(&P[o], P[h].a[k].vid))
                    continue;
                if (point_in_poly(&P[o], P[h].a[k].p)) {
                    best = P[o].area;
                    P[h].parent = (int)o;
                }
                break;
            }
        }
        if (P[h].parent < 0)
            ok = false;
    }
    for (size_t o = 0; o < n && ok; o++) {
        if (P[o].area <= 0)
            continue;
        /* holes of o, bridged nearest first */
        size_t nh = 0;
        for (size_t h = 0; h < n; h++)
            if (P[h].parent == (int)o)
                nh++;
        poly *H = calloc(nh ? nh : 1, sizeof *H);
        if (!H) {
            c->oom = true;
            ok = false;
            break;
        }
        nh = 0;
        for (size_t h = 0; h < n; h++)
            if (P[h].parent == (int)o)
                H[nh++] = P[h];
        for (size_t h = 0; h < nh && ok; h++)
            ok = bridge(c, &P[o], &H[h], H + h + 1, nh - h - 1);
        free(H);
        if (ok)
            ok = ear_clip(c, &P[o], flip);
    }
    return ok && !c->oom;
}

/* Triangulate shape s at level L; facing -A when flip. */
static bool cap(lctx *c, level *L, const mg_shape *s, bool flip)
{
    if (s->n == 0)
        return true;
    poly *P = calloc(s->n, sizeof *P);
    if (!P) {
        c->oom = true;
        return false;
    }
    for (size_t l = 0; l < s->n; l++)
        loop_polygon(c, L, &s->loops[l], &P[l]);
    bool ok = !c->oom && solid_cap_polys(c, P, s->n, flip);
    for (size_t l = 0; l < s->n; l++)
        free(P[l].a);
    free(P);
    return ok && !c->oom;
}

/* ---------------------------------------------------------------- driver */

static bool parallel_to(mg_vec3 n, mg_vec3 A) { return fabs(mg_v3_dot(n, A)) >= 1 - 1e-12; }

bool solid_layers_axis(const mg_eval_part *p, mg_vec3 *axis)
{
    mg_vec3 axes[4] = {p->stock.frame.n, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    int nc = p->src->stock.kind == MG_STOCK_BOX ? 4 : 1;
    for (int k = 0; k < nc; k++) {
        bool all = true;
        for (size_t i = 0; i < p->ncuts && all; i++)
            all = parallel_to(p->cuts[i].frame.n, axes[k]);
        if (all) {
            *axis = axes[k];
            return true;
        }
    }
    return false;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* heights along A where the section changes: the stock's ends and every cut's floor and
 * top, inside the stock */
static size_t event_heights(const mg_eval_part *p, mg_vec3 A, double *h)
{
    size_t n = 0;
    double lo = INFINITY, hi = -INFINITY;
    mg_vec3 c[8];
    for (int k = 0; k < 8; k++)
        c[k] = (mg_vec3){k & 1 ? p->hi.x : p->lo.x, k & 2 ? p->hi.y : p->lo.y, k & 4 ? p->hi.z : p->lo.z};
    for (int k = 0; k < 8; k++) {
        double d = mg_v3_dot(c[k], A);
        lo = fmin(lo, d);
        hi = fmax(hi, d);
    }
    h[n++] = lo;
    h[n++] = hi;
    for (size_t i = 0; i < p->ncuts; i++) {
        const mg_prism *pr = &p->cuts[i];
        double o = mg_v3_dot(pr->frame.origin, A), s = mg_v3_dot(pr->frame.n, A);
        double z[2] = {pr->zlo, pr->zhi};
        for (int k = 0; k < 2; k++) {
            double x = o + s * z[k];
            if (isfinite(x) && x > lo && x < hi)
                h[n++] = x;
        }
    }
    qsort(h, n, sizeof *h, cmp_d);
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        if (m == 0 || h[i] - h[m - 1] > 1e-9)
            h[m++] = h[i];
    return m;
}

static mg_status section_at(const lctx *c, double h, mg_shape *S, mg_error *err)
{
    mg_frame f = {mg_v3_scale(c->A, h), c->u, c->v, c->A};
    mg_frame P = mg_frame_xform(&c->p->place, &f);
    return mg_eval_part_section(c->p, &P, 0, S, err);
}

static mg_status boolean(const mg_shape *a, const mg_shape *b, mg_boolop op, mg_shape *out, mg_error *err)
{
    if (a->n == 0 || b->n == 0) {
        const mg_shape *keep = op == MG_BOOL_DIFFERENCE ? a : (a->n ? a : b);
        if (op == MG_BOOL_INTERSECTION)
            return (memset(out, 0, sizeof *out), MG_OK);
        return mg_shape_copy(out, keep, err);
    }
    return mg_shape_boolean(a, b, op, out, err);
}

mg_status solid_layers_mesh(const mg_eval_part *p, double tol, mg_mesh *out, bool *done, mg_error *err)
{
    *done = false;
    mg_vec3 A;
    if (!solid_layers_axis(p, &A))
        return MG_OK;
    lctx c = {.p = p, .A = A, .tol = tol, .m = out};
    mg_frame fr;
    mg_status st = mg_frame_from_normal((mg_vec3){0, 0, 0}, A, &fr, err);
    if (st)
        return st;
    c.u = fr.u;
    c.v = fr.v;
    double *h = malloc((2 * p->ncuts + 2) * sizeof *h);
    if (!h)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    size_t nh = event_heights(p, A, h);
    /* sections of the slabs; slabs with the same section merge */
    size_t ns = nh - 1;
    mg_shape *S = calloc(ns + 2, sizeof *S);
    double *lh = malloc(nh * sizeof *lh);
    if (!S || !lh) {
        free(h), free(S), free(lh);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    size_t nl = 0, nk = 0; /* kept levels lh[0..nl), sections S[1..nk] between them */
    lh[nl++] = h[0];
    for (size_t k = 0; k < ns && st == MG_OK; k++) {
        mg_shape T;
        st = section_at(&c, 0.5 * (h[k] + h[k + 1]), &T, err);
        if (st)
            break;
        bool same = false;
        if (nk > 0) {
            mg_shape X;
            st = boolean(&S[nk], &T, MG_BOOL_XOR, &X, err);
            same = st == MG_OK && mg_shape_area(&X) <= 1e-9 * (1 + mg_shape_area(&T));
            mg_shape_free(&X);
        }
        if (same) {
            mg_shape_free(&T);
            lh[nl - 1] = h[k + 1];
        } else {
            S[++nk] = T;
            lh[nl++] = h[k + 1];
        }
    }
    free(h);
    /* S[0] and S[nk + 1] are empty: below and above the stock */
    level *L = calloc(nl, sizeof *L);
    mg_shape *U = calloc(nl, sizeof *U), *D = calloc(nl, sizeof *D);
    if (st == MG_OK && (!L || !U || !D))
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t k = 0; k < nl && st == MG_OK; k++) {
        L[k].h = lh[k];
        st = boolean(&S[k], &S[k + 1], MG_BOOL_DIFFERENCE, &U[k], err);
        if (st == MG_OK)
            st = boolean(&S[k + 1], &S[k], MG_BOOL_DIFFERENCE, &D[k], err);
        if (st == MG_OK) {
            level_add_shape(&c, &L[k], &S[k]);
            level_add_shape(&c, &L[k], &S[k + 1]);
            level_add_shape(&c, &L[k], &U[k]);
            level_add_shape(&c, &L[k], &D[k]);
        }
    }
    bool bad = false;
    for (size_t k = 0; k < nl && st == MG_OK && !c.oom && !bad; k++) {
        if (k + 1 < nl)
            walls(&c, &S[k + 1], &L[k], &L[k + 1], &bad);
        if (!cap(&c, &L[k], &U[k], false) || !cap(&c, &L[k], &D[k], true))
            bad = true;
    }
    if (st == MG_OK && c.oom)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t k = 0; k < nl && L && U && D; k++) {
        level_free(&L[k]);
        mg_shape_free(&U[k]);
        mg_shape_free(&D[k]);
    }
    for (size_t k = 0; k <= nk + 1; k++)
        mg_shape_free(&S[k]);
    free(L), free(U), free(D), free(S), free(lh);
    if (st == MG_OK && !bad)
        *done = true;
    return st;
}
