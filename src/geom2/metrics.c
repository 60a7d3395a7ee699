/* Area, perimeter, bounding box, exact signed distance, containment and the CSG
 * pseudo-SDF. */
#include "geom2/kernel.h"

#include <math.h>
#include <stdlib.h>

double mg_loop_signed_area(const mg_loop *l)
{
    double A = 0.0;
    for (size_t i = 0; i < l->n; i++) {
        mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
        A += 0.5 * (a.x * b.y - b.x * a.y);
        mg_arc arc;
        if (a.bulge != 0.0 && mg_seg_arc(a, b, &arc)) {
            double th = arc.sweep;
            A += 0.5 * arc.r * arc.r * (th - sin(th));
        }
    }
    return A;
}

double mg_loop_perimeter(const mg_loop *l)
{
    double P = 0.0;
    for (size_t i = 0; i < l->n; i++) {
        mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
        mg_arc arc;
        if (a.bulge != 0.0 && mg_seg_arc(a, b, &arc))
            P += arc.r * fabs(arc.sweep);
        else
            P += hypot(b.x - a.x, b.y - a.y);
    }
    return P;
}

double mg_shape_area(const mg_shape *s)
{
    double A = 0.0;
    for (size_t i = 0; i < s->n; i++)
        A += mg_loop_signed_area(&s->loops[i]);
    return A;
}

double mg_shape_perimeter(const mg_shape *s)
{
    double P = 0.0;
    for (size_t i = 0; i < s->n; i++)
        P += mg_loop_perimeter(&s->loops[i]);
    return P;
}

size_t mg_shape_vertex_count(const mg_shape *s)
{
    size_t n = 0;
    for (size_t i = 0; i < s->n; i++)
        n += s->loops[i].n;
    return n;
}

mg_bbox2 mg_shape_bbox(const mg_shape *s)
{
    mg_bbox2 bb = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < s->n; i++) {
        mg_bbox2 b = mg_loop_bbox(&s->loops[i]);
        bb.minx = fmin(bb.minx, b.minx);
        bb.miny = fmin(bb.miny, b.miny);
        bb.maxx = fmax(bb.maxx, b.maxx);
        bb.maxy = fmax(bb.maxy, b.maxy);
    }
    return bb;
}

/* Unsigned distance and crossing parity of p against a set of loops (brute force). */
static double loops_dist_parity(const mg_loop *loops, size_t nl, mg_vec2 p, mg_vec2 *closest,
                                int *parity, mg_vec2 *edge_normal)
{
    double best = INFINITY;
    int cross = 0;
    mg_vec2 q = p, nrm = {0, 0};
    for (size_t li = 0; li < nl; li++) {
        const mg_loop *l = &loops[li];
        double orient = mg_loop_signed_area(l) >= 0 ? 1.0 : -1.0;
        for (size_t i = 0; i < l->n; i++) {
            mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
            if (a.x == b.x && a.y == b.y)
                continue;
            gseg g;
            mg_vec2 pa = {a.x, a.y}, pb = {b.x, b.y};
            mg_seg_make(&g, pa, pb, a.bulge);
            cross += gseg_ray_cross(&g, p, 0);
            /* cheap bbox lower bound */
            double dx = fmax(fmax(g.bb.minx - p.x, p.x - g.bb.maxx), 0.0);
            double dy = fmax(fmax(g.bb.miny - p.y, p.y - g.bb.maxy), 0.0);
            if (dx * dx + dy * dy > best * best)
                continue;
            mg_vec2 qq;
            double d = mg_seg_nearest(&g, p, &qq);
            if (d < best) {
                best = d;
                q = qq;
                /* the outward normal at the nearest point itself (for an arc the
                 * tangent turns along the segment; a point on the boundary has no
                 * other direction to go by) */
                double tq = g.arc ? gseg_param(&g, qq, 1e-6 * (1.0 + g.r)) : 0.5;
                mg_vec2 t = mg_seg_tangent(&g, tq >= 0.0 ? tq : 0.5);
                nrm.x = t.y * orient;
                nrm.y = -t.x * orient;
            }
        }
    }
    if (closest)
        *closest = q;
    if (parity)
        *parity = cross & 1;
    if (edge_normal)
        *edge_normal = nrm;
    return best;
}

double mg_shape_sdf(const mg_shape *s, mg_vec2 p, mg_vec2 *grad)
{
    mg_vec2 q, nrm;
    int par = 0;
    double d = loops_dist_parity(s->loops, s->n, p, &q, &par, &nrm);
    double sg = par ? -1.0 : 1.0;
    if (grad) {
        double dx = p.x - q.x, dy = p.y - q.y, L = hypot(dx, dy);
        if (L > 0 && isfinite(L)) {
            grad->x = sg * dx / L;
            grad->y = sg * dy / L;
        } else {
            /* on the boundary: the segment's normal at p, turned to point out of the
             * solid (checked just beside p: loop orientation alone cannot tell a hole
             * from a clockwise outer loop) */
            double h = 1e-7 * (1.0 + fabs(p.x) + fabs(p.y));
            mg_vec2 probe = {p.x + h * nrm.x, p.y + h * nrm.y};
            double f = mg_shape_contains(s, probe) ? -1.0 : 1.0;
            grad->x = f * nrm.x;
            grad->y = f * nrm.y;
        }
    }
    return sg * d;
}

bool mg_shape_contains(const mg_shape *s, mg_vec2 p)
{
    int cross = 0;
    for (size_t li = 0; li < s->n; li++) {
        const mg_loop *l = &s->loops[li];
        for (size_t i = 0; i < l->n; i++) {
            mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
            if (a.x == b.x && a.y == b.y)
                continue;
            if (a.bulge == 0.0 && ((a.y <= p.y) == (b.y <= p.y)))
                continue;
            gseg g;
            mg_vec2 pa = {a.x, a.y}, pb = {b.x, b.y};
            mg_seg_make(&g, pa, pb, a.bulge);
            cross += gseg_ray_cross(&g, p, 0);
        }
    }
    return (cross & 1) != 0;
}

static double loop_sdf(const mg_loop *l, mg_vec2 p)
{
    int par = 0;
    double d = loops_dist_parity(l, 1, p, NULL, &par, NULL);
    return par ? -d : d;
}

static double csg_sdf_rec(const mg_csg *c, mg_vec2 p)
{
    if (!c)
        return INFINITY;
    switch (c->kind) {
    case MG_CSG_LOOP:
        return loop_sdf(&c->loop, p);
    case MG_CSG_UNION: {
        double v = INFINITY;
        for (size_t i = 0; i < c->nkids; i++)
            v = fmin(v, csg_sdf_rec(c->kids[i], p));
        return v;
    }
    case MG_CSG_INTERSECTION: {
        if (c->nkids == 0)
            return INFINITY;
        double v = -INFINITY;
        for (size_t i = 0; i < c->nkids; i++)
            v = fmax(v, csg_sdf_rec(c->kids[i], p));
        return v;
    }
    case MG_CSG_DIFFERENCE: {
        if (c->nkids == 0)
            return INFINITY;
        double v = csg_sdf_rec(c->kids[0], p);
        for (size_t i = 1; i < c->nkids; i++)
            v = fmax(v, -csg_sdf_rec(c->kids[i], p));
        return v;
    }
    case MG_CSG_XOR: {
        if (c->nkids == 0)
            return INFINITY;
        double v = csg_sdf_rec(c->kids[0], p);
        for (size_t i = 1; i < c->nkids; i++) {
            double w = csg_sdf_rec(c->kids[i], p);
            v = fmax(fmin(v, w), -fmax(v, w));
        }
        return v;
    }
    case MG_CSG_COMPLEMENT:
        return c->nkids ? -csg_sdf_rec(c->kids[0], p) : -INFINITY;
    case MG_CSG_OFFSET:
    case MG_CSG_ERODE:
    case MG_CSG_DILATE:
    case MG_CSG_OPEN:
    case MG_CSG_CLOSE: {
        mg_shape sh = {0};
        bool neg = false;
        if (csg_eval_signed(c, &sh, &neg, NULL) != MG_OK) {
            mg_shape_free(&sh);
            return NAN;
        }
        double v = sh.n ? mg_shape_sdf(&sh, p, NULL) : INFINITY;
        mg_shape_free(&sh);
        return neg ? -v : v;
    }
    }
    return NAN;
}

double mg_csg_pseudo_sdf(const mg_csg *c, mg_vec2 p)
{
    return csg_sdf_rec(c, p);
}
