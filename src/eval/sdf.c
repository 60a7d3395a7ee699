/* Signed distance bounds of evaluated parts: the max/min combination of exact 2D signed
 * distances of the prisms (exact in sign, exact away from edges, a lower bound near
 * them), with the unit outward normal of the active surface. Good for ray marching and
 * meshing; membership and volumes use the exact queries of eval.c. */
#include "migumi/eval.h"
#include "migumi/vec.h"

#include <math.h>

/* max(a, b) of two distances of orthogonal slabs/prisms, Euclidean outside the edge where
 * both are positive. ga, gb are unit gradients. */
static double combine_max(double a, mg_vec3 ga, double b, mg_vec3 gb, mg_vec3 *g)
{
    if (a > 0 && b > 0) {
        double d = sqrt(a * a + b * b);
        if (g)
            *g = mg_v3_scale(mg_v3_add(mg_v3_scale(ga, a), mg_v3_scale(gb, b)), 1.0 / d);
        return d;
    }
    if (g)
        *g = a >= b ? ga : gb;
    return a >= b ? a : b;
}

static inline mg_vec3 frame_vec(const mg_frame *f, double x, double y)
{
    return mg_v3_add(mg_v3_scale(f->u, x), mg_v3_scale(f->v, y));
}

/* Distance bound of a prism at a part-frame point; INFINITY for an empty one. `thr`: a
 * value the caller will not use if the result is not below it (box culling). */
static double prism_sdf(const mg_prism *pr, mg_vec3 q, double thr, mg_vec3 *g)
{
    if (!pr->index)
        return INFINITY;
    const mg_frame *f = &pr->frame;
    mg_vec3 d = mg_v3_sub(q, f->origin);
    double x = mg_v3_dot(d, f->u), y = mg_v3_dot(d, f->v), z = mg_v3_dot(d, f->n);
    double dz;
    mg_vec3 gz;
    if (pr->zlo - z > z - pr->zhi) {
        dz = pr->zlo - z;
        gz = mg_v3_scale(f->n, -1);
    } else {
        dz = z - pr->zhi;
        gz = f->n;
    }
    if (dz >= thr)
        return INFINITY;
    double bx = fmax(fmax(pr->bbox.minx - x, x - pr->bbox.maxx), 0.0);
    double by = fmax(fmax(pr->bbox.miny - y, y - pr->bbox.maxy), 0.0);
    if ((bx > 0 || by > 0) && sqrt(bx * bx + by * by) >= thr)
        return INFINITY;
    mg_vec2 g2 = {0, 0};
    double d2 = mg_shape_index_sdf(pr->index, (mg_vec2){x, y}, g ? &g2 : NULL);
    return combine_max(d2, frame_vec(f, g2.x, g2.y), dz, gz, g);
}

double mg_eval_part_sdf_local(const mg_eval_part *p, mg_vec3 q, mg_vec3 *grad)
{
    mg_vec3 gs = {0, 0, 1};
    double fs = prism_sdf(&p->stock, q, INFINITY, grad ? &gs : NULL);
    /* part = stock minus union(cuts): max(fs, -min_i cut_i) */
    double best = INFINITY;
    mg_vec3 bg = {0, 0, 1};
    for (size_t c = 0; c < p->ncuts; c++) {
        mg_vec3 gc = {0, 0, 0};
        double v = prism_sdf(&p->cuts[c], q, fmin(best, -fs), grad ? &gc : NULL);
        if (v < best) {
            best = v;
            bg = gc;
        }
    }
    if (!(best < INFINITY) || fs >= -best) {
        if (grad)
            *grad = gs;
        return fs;
    }
    if (grad)
        *grad = mg_v3_scale(bg, -1);
    return -best;
}

double mg_eval_part_sdf(const mg_eval_part *p, mg_vec3 w, mg_vec3 *grad)
{
    mg_vec3 gl;
    double d = mg_eval_part_sdf_local(p, mg_xform_apply(&p->inv, w), grad ? &gl : NULL);
    if (grad)
        *grad = mg_xform_rotate(&p->place, gl);
    return d;
}
