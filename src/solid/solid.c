/* Parts of a joint in 3D: build the evaluated cut shapes, distance and membership. */
#include "migumi/solid.h"

#include "geom2/kernel.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The segments of a shape with their arc geometry computed once: the same distance and
 * crossing parity as mg_shape_sdf, without rebuilding every segment at every query. */
typedef struct mg_seg_cache {
    gseg *g;
    double *orient; /* +1 / -1: orientation of the segment's loop */
    size_t n;
} mg_seg_cache;

static void seg_cache_free(mg_seg_cache *c)
{
    if (!c)
        return;
    free(c->g);
    free(c->orient);
    free(c);
}

static mg_seg_cache *seg_cache_build(const mg_shape *s)
{
    mg_seg_cache *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    size_t n = 0;
    for (size_t l = 0; l < s->n; l++)
        n += s->loops[l].n;
    c->g = malloc((n ? n : 1) * sizeof *c->g);
    c->orient = malloc((n ? n : 1) * sizeof *c->orient);
    if (!c->g || !c->orient) {
        seg_cache_free(c);
        return NULL;
    }
    for (size_t li = 0; li < s->n; li++) {
        const mg_loop *l = &s->loops[li];
        double orient = mg_loop_signed_area(l) >= 0 ? 1.0 : -1.0;
        for (size_t i = 0; i < l->n; i++) {
            mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
            if (a.x == b.x && a.y == b.y)
                continue;
            gseg_make(&c->g[c->n], (mg_vec2){a.x, a.y}, (mg_vec2){b.x, b.y}, a.bulge);
            c->orient[c->n] = orient;
            c->n++;
        }
    }
    return c;
}

static double seg_cache_sdf(const mg_seg_cache *c, mg_vec2 p, mg_vec2 *grad)
{
    double best = INFINITY;
    int cross = 0;
    mg_vec2 q = p, nrm = {0, 0};
    for (size_t i = 0; i < c->n; i++) {
        const gseg *g = &c->g[i];
        cross += gseg_ray_cross(g, p, 0);
        double dx = fmax(fmax(g->bb.minx - p.x, p.x - g->bb.maxx), 0.0);
        double dy = fmax(fmax(g->bb.miny - p.y, p.y - g->bb.maxy), 0.0);
        if (dx * dx + dy * dy > best * best)
            continue;
        mg_vec2 qq;
        double d = gseg_dist(g, p, &qq);
        if (d < best) {
            best = d;
            q = qq;
            if (grad) {
                mg_vec2 t = gseg_tangent(g, 0.5);
                nrm.x = t.y * c->orient[i];
                nrm.y = -t.x * c->orient[i];
            }
        }
    }
    double sg = (cross & 1) ? -1.0 : 1.0;
    if (grad) {
        double dx = p.x - q.x, dy = p.y - q.y, L = hypot(dx, dy);
        if (L > 0 && isfinite(L)) {
            grad->x = sg * dx / L;
            grad->y = sg * dy / L;
        } else {
            *grad = nrm;
        }
    }
    return sg * best;
}

static inline double dot3(mg_vec3 a, mg_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline mg_vec3 sub3(mg_vec3 a, mg_vec3 b) { return (mg_vec3){a.x - b.x, a.y - b.y, a.z - b.z}; }

mg_xform mg_xform_inverse(const mg_xform *x)
{
    mg_xform r;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            r.rot[i][k] = x->rot[k][i];
    const double t[3] = {x->t.x, x->t.y, x->t.z};
    double o[3];
    for (int i = 0; i < 3; i++)
        o[i] = -(r.rot[i][0] * t[0] + r.rot[i][1] * t[1] + r.rot[i][2] * t[2]);
    r.t = (mg_vec3){o[0], o[1], o[2]};
    return r;
}

static mg_vec3 rot_apply(const mg_xform *x, mg_vec3 p)
{
    return (mg_vec3){x->rot[0][0] * p.x + x->rot[0][1] * p.y + x->rot[0][2] * p.z,
                     x->rot[1][0] * p.x + x->rot[1][1] * p.y + x->rot[1][2] * p.z,
                     x->rot[2][0] * p.x + x->rot[2][1] * p.y + x->rot[2][2] * p.z};
}

void mg_solid_part_set_xform(mg_solid_part *p, const mg_xform *x)
{
    p->place = *x;
    p->inv = mg_xform_inverse(x);
}

void mg_solid_set_state(mg_solid *s, double key)
{
    s->key = key;
    for (size_t i = 0; i < s->nparts; i++) {
        mg_xform x = mg_joint_placement(s->joint, s->parts[i].index, key);
        mg_solid_part_set_xform(&s->parts[i], &x);
    }
}

static void solid_part_free(mg_solid_part *p)
{
    for (size_t c = 0; c < p->ncuts; c++) {
        mg_shape_free(&p->cuts[c].shape);
        seg_cache_free(p->cuts[c].segs);
    }
    seg_cache_free(p->stock_segs);
    free(p->cuts);
    mg_shape_free(&p->stock_shape);
}

void mg_solid_free(mg_solid *s)
{
    if (!s)
        return;
    for (size_t i = 0; i < s->nparts; i++)
        solid_part_free(&s->parts[i]);
    free(s->parts);
    free(s);
}

static mg_status eval_opened(const mg_csg *profile, double r, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    mg_shape raw = {0};
    mg_status st = mg_csg_eval(profile, &raw, err);
    if (st != MG_OK) {
        mg_shape_free(&raw);
        return st;
    }
    if (!(r > 0)) {
        *out = raw;
        return MG_OK;
    }
    st = mg_shape_open(&raw, r, out, err);
    mg_shape_free(&raw);
    return st;
}

static mg_status nomem(mg_error *err)
{
    return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
}

/* one cut of a part: its profile opened at its bit radius */
static mg_status build_cut(const mg_solid *s, const mg_cut *cut, mg_solid_cut *sc, mg_error *err)
{
    sc->src = cut;
    sc->frame = cut->frame;
    sc->depth = cut->depth;
    sc->radius = s->design ? 0.0 : mg_cut_radius(s->joint, cut, s->radius);
    if (!(sc->radius >= 0) || !isfinite(sc->radius))
        return mg_fail(err, MG_ERR_INPUT, NULL, cut->line, cut->col,
                       "cut %s: bit radius must be finite and >= 0", cut->name);
    mg_status st = eval_opened(cut->profile, sc->radius, &sc->shape, err);
    if (st != MG_OK) {
        if (err && err->line == 0) {
            err->line = cut->line;
            err->col = cut->col;
        }
        return st;
    }
    sc->bbox = mg_shape_bbox(&sc->shape);
    if (sc->shape.n == 0)
        sc->bbox = (mg_bbox2){1, 1, 0, 0};
    sc->segs = seg_cache_build(&sc->shape);
    return sc->segs ? MG_OK : nomem(err);
}

/* part i of the solid: its stock and its cuts */
static mg_status build_part(mg_solid *s, size_t i, mg_error *err)
{
    const mg_part *src = &s->joint->parts[i];
    mg_solid_part *p = &s->parts[i];
    p->src = src;
    p->index = i;
    mg_stock_bbox(&src->stock, &p->lo, &p->hi);
    if (src->stock.kind == MG_STOCK_EXTRUDE) {
        mg_status st = mg_csg_eval(src->stock.profile, &p->stock_shape, err);
        if (st != MG_OK)
            return st;
        p->stock_segs = seg_cache_build(&p->stock_shape);
        if (!p->stock_segs)
            return nomem(err);
    }
    p->cuts = calloc(src->ncuts ? src->ncuts : 1, sizeof *p->cuts);
    if (!p->cuts)
        return nomem(err);
    p->ncuts = src->ncuts;
    for (size_t c = 0; c < src->ncuts; c++) {
        mg_status st = build_cut(s, &src->cuts[c], &p->cuts[c], err);
        if (st != MG_OK)
            return st;
    }
    return MG_OK;
}

mg_status mg_solid_build(const mg_joint *j, double radius, double key, unsigned flags,
                         mg_solid **out, mg_error *err)
{
    *out = NULL;
    mg_solid *s = calloc(1, sizeof *s);
    if (!s)
        return nomem(err);
    s->joint = j;
    s->design = (flags & MG_SOLID_DESIGN) != 0;
    s->radius = s->design ? 0.0 : (isnan(radius) ? j->tool_radius : radius);
    if (!(s->radius >= 0) || !isfinite(s->radius)) {
        free(s);
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "bit radius must be finite and >= 0");
    }
    s->parts = calloc(j->nparts ? j->nparts : 1, sizeof *s->parts);
    if (!s->parts) {
        free(s);
        return nomem(err);
    }
    s->nparts = j->nparts;
    for (size_t i = 0; i < j->nparts; i++) {
        mg_status st = build_part(s, i, err);
        if (st != MG_OK) {
            mg_solid_free(s);
            return st;
        }
    }
    mg_solid_set_state(s, key);
    *out = s;
    return MG_OK;
}

/* ---- distance ---- */

/* Combine two distances of an intersection of orthogonal slabs/prisms exactly outside
 * the edge: both positive -> Euclidean. ga/gb are the unit gradients. */
static double combine_max(double a, mg_vec3 ga, double b, mg_vec3 gb, mg_vec3 *g)
{
    if (a > 0 && b > 0) {
        double d = sqrt(a * a + b * b);
        if (g)
            *g = (mg_vec3){(a * ga.x + b * gb.x) / d, (a * ga.y + b * gb.y) / d,
                           (a * ga.z + b * gb.z) / d};
        return d;
    }
    if (a >= b) {
        if (g)
            *g = ga;
        return a;
    }
    if (g)
        *g = gb;
    return b;
}

static double box_sdf(mg_vec3 lo, mg_vec3 hi, mg_vec3 p, mg_vec3 *g)
{
    double c[3] = {(lo.x + hi.x) / 2, (lo.y + hi.y) / 2, (lo.z + hi.z) / 2};
    double h[3] = {(hi.x - lo.x) / 2, (hi.y - lo.y) / 2, (hi.z - lo.z) / 2};
    double q[3] = {p.x - c[0], p.y - c[1], p.z - c[2]};
    double d[3], sg[3];
    for (int k = 0; k < 3; k++) {
        sg[k] = q[k] < 0 ? -1.0 : 1.0;
        d[k] = fabs(q[k]) - h[k];
    }
    double o2 = 0;
    for (int k = 0; k < 3; k++)
        if (d[k] > 0)
            o2 += d[k] * d[k];
    if (o2 > 0) {
        double o = sqrt(o2);
        if (g) {
            double v[3];
            for (int k = 0; k < 3; k++)
                v[k] = d[k] > 0 ? sg[k] * d[k] / o : 0;
            *g = (mg_vec3){v[0], v[1], v[2]};
        }
        return o;
    }
    int m = 0;
    for (int k = 1; k < 3; k++)
        if (d[k] > d[m])
            m = k;
    if (g) {
        double v[3] = {0, 0, 0};
        v[m] = sg[m];
        *g = (mg_vec3){v[0], v[1], v[2]};
    }
    return d[m];
}

static inline mg_vec3 frame_vec(const mg_frame *f, double x, double y, double z)
{
    return (mg_vec3){x * f->u.x + y * f->v.x + z * f->n.x, x * f->u.y + y * f->v.y + z * f->n.y,
                     x * f->u.z + y * f->v.z + z * f->n.z};
}

static double stock_sdf(const mg_solid_part *p, mg_vec3 q, mg_vec3 *g)
{
    const mg_stock *st = &p->src->stock;
    switch (st->kind) {
    case MG_STOCK_BOX:
        return box_sdf(st->min, st->max, q, g);
    case MG_STOCK_CYLINDER: {
        mg_vec3 a = st->axis;
        double al = sqrt(dot3(a, a));
        if (al > 0)
            a = (mg_vec3){a.x / al, a.y / al, a.z / al};
        mg_vec3 d = sub3(q, st->base);
        double t = dot3(d, a);
        mg_vec3 rv = {d.x - t * a.x, d.y - t * a.y, d.z - t * a.z};
        double rho = sqrt(dot3(rv, rv));
        mg_vec3 gr = rho > 1e-300 ? (mg_vec3){rv.x / rho, rv.y / rho, rv.z / rho}
                                  : frame_vec(&st->frame, 1, 0, 0);
        double dr = rho - st->radius;
        double da;
        mg_vec3 ga;
        if (-t > t - st->length) {
            da = -t;
            ga = (mg_vec3){-a.x, -a.y, -a.z};
        } else {
            da = t - st->length;
            ga = a;
        }
        return combine_max(dr, gr, da, ga, g);
    }
    case MG_STOCK_EXTRUDE: {
        const mg_frame *f = &st->frame;
        mg_vec3 d = sub3(q, f->origin);
        double x = dot3(d, f->u), y = dot3(d, f->v), z = dot3(d, f->n);
        mg_vec2 g2 = {0, 0};
        double d2 = p->stock_shape.n && p->stock_segs ? seg_cache_sdf(p->stock_segs, (mg_vec2){x, y}, &g2) : INFINITY;
        double dz;
        mg_vec3 gz;
        if (-z > z - st->height) {
            dz = -z;
            gz = (mg_vec3){-f->n.x, -f->n.y, -f->n.z};
        } else {
            dz = z - st->height;
            gz = f->n;
        }
        return combine_max(d2, frame_vec(f, g2.x, g2.y, 0), dz, gz, g);
    }
    }
    if (g)
        *g = (mg_vec3){0, 0, 1};
    return INFINITY;
}

double mg_solid_part_sdf_local(const mg_solid_part *p, mg_vec3 q, mg_vec3 *grad)
{
    mg_vec3 gs = {0, 0, 1};
    double fs = stock_sdf(p, q, grad ? &gs : NULL);
    /* part = stock minus union(cuts): max(fs, -min_i cut_i) */
    double best = INFINITY;
    long bi = -1;
    mg_vec3 bg = {0, 0, 1};
    for (size_t c = 0; c < p->ncuts; c++) {
        const mg_solid_cut *sc = &p->cuts[c];
        if (sc->bbox.minx > sc->bbox.maxx)
            continue;
        const mg_frame *f = &sc->frame;
        mg_vec3 d = sub3(q, f->origin);
        double x = dot3(d, f->u), y = dot3(d, f->v), z = dot3(d, f->n);
        double dzv = -(z + sc->depth);
        double thr = fmin(best, -fs);
        if (dzv >= thr)
            continue;
        double bx = fmax(fmax(sc->bbox.minx - x, x - sc->bbox.maxx), 0.0);
        double by = fmax(fmax(sc->bbox.miny - y, y - sc->bbox.maxy), 0.0);
        if (bx > 0 || by > 0) {
            double lb = sqrt(bx * bx + by * by);
            if (lb >= thr)
                continue;
        }
        mg_vec2 g2 = {0, 0};
        double d2 = seg_cache_sdf(sc->segs, (mg_vec2){x, y}, grad ? &g2 : NULL);
        mg_vec3 gc = {0, 0, 0};
        double v = combine_max(d2, frame_vec(f, g2.x, g2.y, 0), dzv,
                               (mg_vec3){-f->n.x, -f->n.y, -f->n.z}, grad ? &gc : NULL);
        if (v < best) {
            best = v;
            bi = (long)c;
            bg = gc;
        }
    }
    if (bi < 0 || fs >= -best) {
        if (grad)
            *grad = gs;
        return fs;
    }
    if (grad)
        *grad = (mg_vec3){-bg.x, -bg.y, -bg.z};
    return -best;
}

double mg_solid_part_sdf(const mg_solid_part *p, mg_vec3 w, mg_vec3 *grad)
{
    mg_vec3 q = mg_xform_apply(&p->inv, w);
    mg_vec3 gl;
    double d = mg_solid_part_sdf_local(p, q, grad ? &gl : NULL);
    if (grad)
        *grad = rot_apply(&p->place, gl);
    return d;
}

bool mg_solid_part_contains_local(const mg_solid_part *p, mg_vec3 q)
{
    const mg_stock *st = &p->src->stock;
    if (st->kind == MG_STOCK_EXTRUDE) {
        const mg_frame *f = &st->frame;
        mg_vec3 d = sub3(q, f->origin);
        double z = dot3(d, f->n);
        if (!(z > 0 && z < st->height))
            return false;
        if (!mg_shape_contains(&p->stock_shape, (mg_vec2){dot3(d, f->u), dot3(d, f->v)}))
            return false;
    } else if (!(stock_sdf(p, q, NULL) < 0)) {
        return false;
    }
    for (size_t c = 0; c < p->ncuts; c++) {
        const mg_solid_cut *sc = &p->cuts[c];
        if (sc->bbox.minx > sc->bbox.maxx)
            continue;
        const mg_frame *f = &sc->frame;
        mg_vec3 d = sub3(q, f->origin);
        double z = dot3(d, f->n);
        if (z < -sc->depth)
            continue;
        double x = dot3(d, f->u), y = dot3(d, f->v);
        if (x < sc->bbox.minx || x > sc->bbox.maxx || y < sc->bbox.miny || y > sc->bbox.maxy)
            continue;
        if (mg_shape_contains(&sc->shape, (mg_vec2){x, y}))
            return false;
    }
    return true;
}

bool mg_solid_part_contains(const mg_solid_part *p, mg_vec3 w)
{
    return mg_solid_part_contains_local(p, mg_xform_apply(&p->inv, w));
}

void mg_solid_part_bbox(const mg_solid_part *p, mg_vec3 *lo, mg_vec3 *hi)
{
    *lo = (mg_vec3){INFINITY, INFINITY, INFINITY};
    *hi = (mg_vec3){-INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 8; k++) {
        mg_vec3 c = {(k & 1) ? p->hi.x : p->lo.x, (k & 2) ? p->hi.y : p->lo.y,
                     (k & 4) ? p->hi.z : p->lo.z};
        mg_vec3 w = mg_xform_apply(&p->place, c);
        lo->x = fmin(lo->x, w.x);
        lo->y = fmin(lo->y, w.y);
        lo->z = fmin(lo->z, w.z);
        hi->x = fmax(hi->x, w.x);
        hi->y = fmax(hi->y, w.y);
        hi->z = fmax(hi->z, w.z);
    }
}

mg_vec3 mg_solid_part_center(const mg_solid_part *p)
{
    mg_vec3 lo, hi;
    mg_solid_part_bbox(p, &lo, &hi);
    return (mg_vec3){(lo.x + hi.x) / 2, (lo.y + hi.y) / 2, (lo.z + hi.z) / 2};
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

double mg_solid_part_min_arc_radius(const mg_solid_part *p)
{
    double m = shape_min_arc(&p->stock_shape);
    if (p->src->stock.kind == MG_STOCK_CYLINDER)
        m = fmin(m, p->src->stock.radius);
    for (size_t c = 0; c < p->ncuts; c++)
        m = fmin(m, shape_min_arc(&p->cuts[c].shape));
    return m;
}

void mg_solid_explode_offsets(const mg_solid *s, double scale, mg_vec3 *out)
{
    const mg_joint *j = s->joint;
    for (size_t i = 0; i < s->nparts; i++)
        out[i] = (mg_vec3){0, 0, 0};
    if (s->nparts == 0)
        return;
    if (j->nstates > 0) {
        double key = j->states[j->nstates - 1].key;
        for (size_t i = 0; i < s->nparts; i++) {
            const mg_solid_part *p = &s->parts[i];
            mg_vec3 c = {(p->lo.x + p->hi.x) / 2, (p->lo.y + p->hi.y) / 2, (p->lo.z + p->hi.z) / 2};
            mg_xform x = mg_joint_placement(j, p->index, key);
            mg_vec3 w = mg_xform_apply(&x, c);
            out[i] = (mg_vec3){(w.x - c.x) * scale, (w.y - c.y) * scale, (w.z - c.z) * scale};
        }
        return;
    }
    /* no states: push parts apart along the line from the joint centre to each part */
    mg_vec3 m = {0, 0, 0}, lo = {INFINITY, INFINITY, INFINITY}, hi = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < s->nparts; i++) {
        const mg_solid_part *p = &s->parts[i];
        m.x += (p->lo.x + p->hi.x) / 2;
        m.y += (p->lo.y + p->hi.y) / 2;
        m.z += (p->lo.z + p->hi.z) / 2;
        lo = (mg_vec3){fmin(lo.x, p->lo.x), fmin(lo.y, p->lo.y), fmin(lo.z, p->lo.z)};
        hi = (mg_vec3){fmax(hi.x, p->hi.x), fmax(hi.y, p->hi.y), fmax(hi.z, p->hi.z)};
    }
    double n = (double)s->nparts;
    m = (mg_vec3){m.x / n, m.y / n, m.z / n};
    mg_vec3 ext = sub3(hi, lo);
    double diag = sqrt(dot3(ext, ext));
    for (size_t i = 0; i < s->nparts; i++) {
        const mg_solid_part *p = &s->parts[i];
        mg_vec3 c = {(p->lo.x + p->hi.x) / 2, (p->lo.y + p->hi.y) / 2, (p->lo.z + p->hi.z) / 2};
        mg_vec3 d = sub3(c, m);
        double l = sqrt(dot3(d, d));
        if (l < 1e-9 * (diag + 1))
            continue;
        double k = 0.3 * diag * scale / l;
        out[i] = (mg_vec3){d.x * k, d.y * k, d.z * k};
    }
}
