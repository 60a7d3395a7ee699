/* Exact 2D cross-sections of parts in arbitrary planes (mg_an_part_section). */
#include "an_internal.h"

#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- shape helpers */

mg_status an_bool(const mg_shape *a, const mg_shape *b, mg_boolop op, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    bool ea = a->n == 0, eb = b->n == 0;
    switch (op) {
    case MG_BOOL_UNION:
    case MG_BOOL_XOR:
        if (ea)
            return mg_shape_copy(out, b, err);
        if (eb)
            return mg_shape_copy(out, a, err);
        break;
    case MG_BOOL_INTERSECTION:
        if (ea || eb)
            return MG_OK;
        break;
    case MG_BOOL_DIFFERENCE:
        if (ea)
            return MG_OK;
        if (eb)
            return mg_shape_copy(out, a, err);
        break;
    }
    /* disjoint boxes shortcut */
    mg_bbox2 ba = mg_shape_bbox(a), bb = mg_shape_bbox(b);
    bool disjoint = ba.maxx < bb.minx || bb.maxx < ba.minx || ba.maxy < bb.miny || bb.maxy < ba.miny;
    if (disjoint) {
        if (op == MG_BOOL_INTERSECTION)
            return MG_OK;
        if (op == MG_BOOL_DIFFERENCE)
            return mg_shape_copy(out, a, err);
    }
    return mg_shape_boolean(a, b, op, out, err);
}

mg_status an_bool_acc(mg_shape *acc, const mg_shape *b, mg_boolop op, mg_error *err)
{
    mg_shape r;
    mg_status st = an_bool(acc, b, op, &r, err);
    if (st) {
        mg_shape_free(&r);
        return st;
    }
    mg_shape_free(acc);
    *acc = r;
    return MG_OK;
}

static mg_status push_pt(mg_vertex **v, size_t *n, size_t *cap, double x, double y, double bulge,
                         mg_error *err)
{
    if (*n == *cap) {
        size_t nc = *cap ? 2 * *cap : 16;
        mg_vertex *nv = realloc(*v, nc * sizeof *nv);
        if (!nv)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        *v = nv;
        *cap = nc;
    }
    (*v)[(*n)++] = (mg_vertex){x, y, bulge};
    return MG_OK;
}

mg_status an_shape_affine(const mg_shape *s, const double A[2][2], mg_vec2 t, double tol,
                          mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (!(tol > 0))
        tol = 1e-3;
    double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    /* similarity: columns orthogonal and of equal length */
    double c0 = A[0][0] * A[0][0] + A[1][0] * A[1][0], c1 = A[0][1] * A[0][1] + A[1][1] * A[1][1];
    double c01 = A[0][0] * A[0][1] + A[1][0] * A[1][1];
    bool sim = fabs(c0 - c1) <= 1e-12 * (c0 + c1) && fabs(c01) <= 1e-12 * (c0 + c1);
    mg_vertex *v = NULL;
    size_t cap = 0;
    mg_status st = MG_OK;
    for (size_t l = 0; l < s->n && !st; l++) {
        const mg_loop *lp = &s->loops[l];
        size_t n = 0;
        for (size_t i = 0; i < lp->n && !st; i++) {
            mg_vertex a = lp->v[i], b = lp->v[(i + 1) % lp->n];
            double x = A[0][0] * a.x + A[0][1] * a.y + t.x, y = A[1][0] * a.x + A[1][1] * a.y + t.y;
            mg_arc arc;
            if (a.bulge != 0 && !sim && mg_seg_arc(a, b, &arc)) {
                double sw = fabs(arc.sweep);
                double h = tol < arc.r ? 2 * acos(1 - tol / arc.r) : MG_PI / 2;
                /* the map can stretch chord errors by its largest singular value */
                double smax = sqrt(fmax(c0, c1) + fabs(c01));
                if (smax > 1)
                    h /= smax;
                size_t m = (size_t)ceil(sw / fmax(h, 1e-6));
                if (m < 2)
                    m = 2;
                if (m > 4096)
                    m = 4096;
                /* interior vertices on the radius that makes every chord triangle's area
                 * equal its sector's, so the flattened area is nearly unbiased */
                double phi = sw / (double)m;
                double rho = arc.r * sqrt(phi / sin(phi));
                for (size_t k = 0; k < m && !st; k++) {
                    double ang = arc.a0 + arc.sweep * (double)k / (double)m;
                    double px = arc.c.x + rho * cos(ang), py = arc.c.y + rho * sin(ang);
                    if (k == 0) {
                        px = a.x;
                        py = a.y;
                    }
                    st = push_pt(&v, &n, &cap, A[0][0] * px + A[0][1] * py + t.x,
                                 A[1][0] * px + A[1][1] * py + t.y, 0, err);
                }
            } else {
                double bl = (sim && a.bulge != 0) ? (det < 0 ? -a.bulge : a.bulge) : 0;
                st = push_pt(&v, &n, &cap, x, y, bl, err);
            }
        }
        if (st || n < 2)
            continue;
        mg_loop nl = {0};
        st = mg_loop_init(&nl, n, err);
        if (st)
            break;
        for (size_t k = 0; k < n; k++) {
            if (det < 0) {
                /* reverse: new segment k runs along old segment n-2-k backwards */
                size_t o = (n - 1 - k);
                size_t so = (2 * n - 2 - k) % n;
                nl.v[k].x = v[o].x;
                nl.v[k].y = v[o].y;
                nl.v[k].bulge = -v[so].bulge;
            } else {
                nl.v[k] = v[k];
            }
        }
        if (fabs(mg_loop_signed_area(&nl)) > 0)
            st = mg_shape_add_loop(out, &nl, err);
        mg_loop_free(&nl);
    }
    free(v);
    if (st)
        mg_shape_free(out);
    return st;
}

mg_csg *an_shape_to_csg(const mg_shape *s)
{
    /* outer loops (positive area) unioned, holes (negative area, reversed) subtracted:
     * the normalised shape has holes inside outers, so union(outers) - union(holes) */
    mg_csg *outer = mg_csg_new(MG_CSG_UNION), *holes = mg_csg_new(MG_CSG_UNION);
    if (!outer || !holes) {
        mg_csg_free(outer);
        mg_csg_free(holes);
        return NULL;
    }
    for (size_t l = 0; l < s->n; l++) {
        const mg_loop *lp = &s->loops[l];
        double A = mg_loop_signed_area(lp);
        mg_csg *leaf;
        if (A >= 0) {
            leaf = mg_csg_new_loop(lp->v, lp->n);
        } else {
            mg_vertex *rv = malloc(lp->n * sizeof *rv);
            if (!rv) {
                mg_csg_free(outer);
                mg_csg_free(holes);
                return NULL;
            }
            size_t n = lp->n;
            for (size_t k = 0; k < n; k++) {
                rv[k].x = lp->v[n - 1 - k].x;
                rv[k].y = lp->v[n - 1 - k].y;
                rv[k].bulge = -lp->v[(2 * n - 2 - k) % n].bulge;
            }
            leaf = mg_csg_new_loop(rv, n);
            free(rv);
        }
        if (!leaf || mg_csg_add_kid(A >= 0 ? outer : holes, leaf, NULL) != MG_OK) {
            mg_csg_free(leaf);
            mg_csg_free(outer);
            mg_csg_free(holes);
            return NULL;
        }
    }
    mg_csg *res = outer;
    if (outer->nkids == 1) {
        res = outer->kids[0];
        outer->kids[0] = NULL;
        outer->nkids = 0;
        mg_csg_free(outer);
    }
    if (holes->nkids == 0) {
        mg_csg_free(holes);
        return res;
    }
    mg_csg *d = mg_csg_new(MG_CSG_DIFFERENCE);
    if (!d || mg_csg_add_kid(d, res, NULL) != MG_OK) {
        mg_csg_free(d);
        mg_csg_free(res);
        mg_csg_free(holes);
        return NULL;
    }
    for (size_t k = 0; k < holes->nkids; k++) {
        if (mg_csg_add_kid(d, holes->kids[k], NULL) != MG_OK) {
            for (size_t m = k; m < holes->nkids; m++)
                mg_csg_free(holes->kids[m]);
            holes->nkids = 0;
            mg_csg_free(holes);
            mg_csg_free(d);
            return NULL;
        }
        holes->kids[k] = NULL;
    }
    holes->nkids = 0;
    mg_csg_free(holes);
    return d;
}

/* ---------------------------------------------------------------- sections */

typedef struct bound2 { double x0, y0, x1, y1; } bound2;

/* Sutherland-Hodgman: keep a x + b y + c >= 0 */
static size_t clip_halfplane(const mg_vec2 *in, size_t n, double a, double b, double c, mg_vec2 *out)
{
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
        mg_vec2 p = in[i], q = in[(i + 1) % n];
        double fp = a * p.x + b * p.y + c, fq = a * q.x + b * q.y + c;
        if (fp >= 0)
            out[m++] = p;
        if ((fp >= 0) != (fq >= 0)) {
            double s = fp / (fp - fq);
            out[m++] = (mg_vec2){p.x + s * (q.x - p.x), p.y + s * (q.y - p.y)};
        }
    }
    return m;
}

static mg_status prism_section(const mg_prism *pr, const mg_frame *P, const bound2 *bd, double tol,
                               mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (pr->shape.n == 0)
        return MG_OK;
    const mg_frame *f = &pr->frame;
    mg_vec3 od = an_sub3(P->origin, f->origin);
    double A[2][2] = {{an_dot3(P->u, f->u), an_dot3(P->v, f->u)}, {an_dot3(P->u, f->v), an_dot3(P->v, f->v)}};
    double b[2] = {an_dot3(od, f->u), an_dot3(od, f->v)};
    double c1 = an_dot3(P->u, f->n), c2 = an_dot3(P->v, f->n), c0 = an_dot3(od, f->n);
    double cn = sqrt(c1 * c1 + c2 * c2);
    double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    mg_status st;
    if (cn <= 1e-12) {
        if (c0 < pr->zlo || c0 > pr->zhi)
            return MG_OK;
        /* orthogonal A: inverse = transpose */
        double Ai[2][2] = {{A[0][0], A[1][0]}, {A[0][1], A[1][1]}};
        mg_vec2 t = {-(Ai[0][0] * b[0] + Ai[0][1] * b[1]), -(Ai[1][0] * b[0] + Ai[1][1] * b[1])};
        return an_shape_affine(&pr->shape, Ai, t, tol, out, err);
    }
    double ex = c1 / cn, ey = c2 / cn;
    /* extent of the bound along e and e_perp */
    double cx[4] = {bd->x0, bd->x1, bd->x1, bd->x0}, cy[4] = {bd->y0, bd->y0, bd->y1, bd->y1};
    double tb = 0, sb = 0;
    for (int k = 0; k < 4; k++) {
        tb = fmax(tb, fabs(cx[k] * ex + cy[k] * ey));
        sb = fmax(sb, fabs(-cx[k] * ey + cy[k] * ex));
    }
    tb += 1;
    sb += 1;
    if (fabs(det) <= 1e-12) {
        /* the cut normal lies in the plane: rectangles */
        double pxv = -ey, pyv = ex; /* e_perp */
        mg_vec2 D = {A[0][0] * pxv + A[0][1] * pyv, A[1][0] * pxv + A[1][1] * pyv};
        mg_ivals iv = {0};
        st = mg_shape_line(&pr->shape, (mg_vec2){b[0], b[1]}, D, &iv, err);
        if (st) {
            mg_ivals_free(&iv);
            return st;
        }
        double t0 = (pr->zlo - c0) / cn, t1 = (pr->zhi - c0) / cn;
        if (t0 < -tb)
            t0 = -tb;
        if (t1 > tb)
            t1 = tb;
        for (size_t i = 0; i < iv.n && !st && t1 > t0; i++) {
            double s0 = fmax(iv.t[2 * i], -sb), s1 = fmin(iv.t[2 * i + 1], sb);
            if (!(s1 > s0))
                continue;
            mg_vec2 q[4] = {{s0 * pxv + t0 * ex, s0 * pyv + t0 * ey},
                            {s1 * pxv + t0 * ex, s1 * pyv + t0 * ey},
                            {s1 * pxv + t1 * ex, s1 * pyv + t1 * ey},
                            {s0 * pxv + t1 * ex, s0 * pyv + t1 * ey}};
            mg_shape r;
            st = an_polygon_shape(q, 4, &r, err);
            for (size_t l = 0; l < r.n && !st; l++)
                st = mg_shape_add_loop(out, &r.loops[l], err);
            mg_shape_free(&r);
        }
        mg_ivals_free(&iv);
        if (st)
            mg_shape_free(out);
        return st;
    }
    /* oblique: affine pre-image of the profile, clipped to zlo <= Z <= zhi */
    double Ai[2][2] = {{A[1][1] / det, -A[0][1] / det}, {-A[1][0] / det, A[0][0] / det}};
    mg_vec2 t = {-(Ai[0][0] * b[0] + Ai[0][1] * b[1]), -(Ai[1][0] * b[0] + Ai[1][1] * b[1])};
    mg_shape pre;
    st = an_shape_affine(&pr->shape, Ai, t, tol, &pre, err);
    if (st)
        return st;
    mg_vec2 poly[16], tmp[16];
    size_t n = 4;
    poly[0] = (mg_vec2){bd->x0, bd->y0};
    poly[1] = (mg_vec2){bd->x1, bd->y0};
    poly[2] = (mg_vec2){bd->x1, bd->y1};
    poly[3] = (mg_vec2){bd->x0, bd->y1};
    n = clip_halfplane(poly, n, c1, c2, c0 - pr->zlo, tmp); /* Z - zlo >= 0 */
    memcpy(poly, tmp, n * sizeof *poly);
    if (isfinite(pr->zhi)) {
        n = clip_halfplane(poly, n, -c1, -c2, pr->zhi - c0, tmp);
        memcpy(poly, tmp, n * sizeof *poly);
    }
    mg_shape strip;
    st = an_polygon_shape(poly, n, &strip, err);
    if (!st)
        st = an_bool(&pre, &strip, MG_BOOL_INTERSECTION, out, err);
    mg_shape_free(&pre);
    mg_shape_free(&strip);
    return st;
}

static bound2 plane_bound(const mg_an_part *p, const mg_frame *P)
{
    bound2 b = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 8; k++) {
        mg_vec3 c = {(k & 1) ? p->hi.x : p->lo.x, (k & 2) ? p->hi.y : p->lo.y, (k & 4) ? p->hi.z : p->lo.z};
        mg_vec3 d = an_sub3(c, P->origin);
        double x = an_dot3(d, P->u), y = an_dot3(d, P->v);
        b.x0 = fmin(b.x0, x);
        b.x1 = fmax(b.x1, x);
        b.y0 = fmin(b.y0, y);
        b.y1 = fmax(b.y1, y);
    }
    double m = 1 + 0.01 * fmax(b.x1 - b.x0, b.y1 - b.y0);
    b.x0 -= m;
    b.y0 -= m;
    b.x1 += m;
    b.y1 += m;
    return b;
}

mg_status mg_an_part_section(const mg_an_joint *a, size_t part, const mg_frame *plane,
                             double flatten_tol, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (part >= a->nparts)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "part index %zu out of range", part);
    const mg_an_part *p = &a->parts[part];
    mg_frame P = an_frame_xform(&p->inv, plane); /* into the part's frame */
    bound2 bd = plane_bound(p, &P);
    mg_status st = prism_section(&p->stock, &P, &bd, flatten_tol, out, err);
    for (size_t c = 0; c < p->ncuts && !st && out->n > 0; c++) {
        mg_shape cs;
        st = prism_section(&p->cuts[c], &P, &bd, flatten_tol, &cs, err);
        if (!st && cs.n > 0)
            st = an_bool_acc(out, &cs, MG_BOOL_DIFFERENCE, err);
        mg_shape_free(&cs);
    }
    if (st)
        mg_shape_free(out);
    return st;
}

mg_status mg_part_section(const mg_joint *j, size_t part, double radius, unsigned flags,
                          double key, const mg_frame *plane, double flatten_tol, mg_shape *out,
                          mg_error *err)
{
    memset(out, 0, sizeof *out);
    mg_an_joint *a;
    mg_status st = mg_an_build(j, radius, flags, key, &a, err);
    if (st)
        return st;
    st = mg_an_part_section(a, part, plane, flatten_tol, out, err);
    mg_an_free(a);
    return st;
}

/* ---------------------------------------------------------------- Gauss-Legendre */

void an_gauss(int n, double *x, double *w)
{
    for (int i = 0; i < n; i++) {
        double z = cos(MG_PI * (i + 0.75) / (n + 0.5)), dp = 1;
        for (int it = 0; it < 100; it++) {
            double p0 = 1, p1 = z;
            for (int k = 2; k <= n; k++) {
                double p2 = ((2.0 * k - 1) * z * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            if (n == 1) {
                p1 = z;
                p0 = 1;
            }
            dp = n * (z * p1 - p0) / (z * z - 1);
            double dz = p1 / dp;
            z -= dz;
            if (fabs(dz) < 1e-16)
                break;
        }
        x[i] = z;
        w[i] = 2 / ((1 - z * z) * dp * dp);
    }
}
