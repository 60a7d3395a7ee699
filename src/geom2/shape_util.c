/* Small shape constructors and maps used by every module above the kernel: rectangles,
 * polygons, circles, affine images (arcs kept under similarities, flattened otherwise)
 * and the conversion of a normalised shape back into a CSG tree. */
#include "kernel.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

mg_status mg_shape_rect(double x0, double y0, double x1, double y1, mg_shape *out, mg_error *err)
{
    mg_vec2 p[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
    return mg_shape_polygon(p, 4, out, err);
}

mg_status mg_shape_polygon(const mg_vec2 *pts, size_t n, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (n < 3)
        return MG_OK;
    double A = 0;
    for (size_t i = 0; i < n; i++) {
        mg_vec2 a = pts[i], b = pts[(i + 1) % n];
        A += a.x * b.y - a.y * b.x;
    }
    if (!(fabs(A) > 0))
        return MG_OK;
    mg_loop l;
    mg_status st = mg_loop_init(&l, n, err);
    if (st)
        return st;
    for (size_t i = 0; i < n; i++) {
        size_t k = A > 0 ? i : n - 1 - i;
        l.v[i].x = pts[k].x;
        l.v[i].y = pts[k].y;
        l.v[i].bulge = 0;
    }
    st = mg_shape_add_loop(out, &l, err);
    mg_loop_free(&l);
    return st;
}

mg_status mg_shape_circle(double r, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    mg_loop l;
    mg_status st = mg_loop_init(&l, 2, err);
    if (st)
        return st;
    l.v[0] = (mg_vertex){-r, 0, 1};
    l.v[1] = (mg_vertex){r, 0, 1};
    st = mg_shape_add_loop(out, &l, err);
    mg_loop_free(&l);
    return st;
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

mg_status mg_shape_affine(const mg_shape *s, const double A[2][2], mg_vec2 t, double tol,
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

mg_csg *mg_shape_to_csg(const mg_shape *s)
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

mg_status mg_shape_boolean_into(mg_shape *acc, const mg_shape *b, mg_boolop op, mg_error *err)
{
    mg_shape r;
    mg_status st = mg_shape_boolean(acc, b, op, &r, err);
    if (st) {
        mg_shape_free(&r);
        return st;
    }
    mg_shape_free(acc);
    *acc = r;
    return MG_OK;
}
