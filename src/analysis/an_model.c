/* Evaluated joints for the analysis: stock and cut prisms, exact line/part intervals,
 * point membership, 1D interval algebra. */
#include "an_internal.h"

#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

mg_vec3 an_rot(const mg_xform *x, mg_vec3 p)
{
    return (mg_vec3){x->rot[0][0] * p.x + x->rot[0][1] * p.y + x->rot[0][2] * p.z,
                     x->rot[1][0] * p.x + x->rot[1][1] * p.y + x->rot[1][2] * p.z,
                     x->rot[2][0] * p.x + x->rot[2][1] * p.y + x->rot[2][2] * p.z};
}

mg_frame an_frame_xform(const mg_xform *x, const mg_frame *f)
{
    mg_frame w;
    w.origin = mg_xform_apply(x, f->origin);
    w.u = an_rot(x, f->u);
    w.v = an_rot(x, f->v);
    w.n = an_rot(x, f->n);
    return w;
}

mg_xform an_xform_inverse(const mg_xform *x)
{
    mg_xform r;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            r.rot[i][k] = x->rot[k][i];
    mg_vec3 t = an_rot(&r, x->t);
    r.t = (mg_vec3){-t.x, -t.y, -t.z};
    return r;
}

long iv_count_centres(const mg_ivals *s, double lo, double h, long n)
{
    /* Centres within 1e-6 cells of an end point are left out: boundary points are
     * ambiguous, and the same face computed from two shapes (a profile and its opening,
     * or two mating parts) must not be decided two ways when the lattice hits it. */
    const double eps = 1e-6;
    long c = 0;
    for (size_t i = 0; i < s->n; i++) {
        double a = (s->t[2 * i] - lo) / h - 0.5 + eps, b = (s->t[2 * i + 1] - lo) / h - 0.5 - eps;
        if (!(b >= a))
            continue;
        if (b < 0 || a > (double)(n - 1))
            continue;
        long k0 = a <= 0 ? 0 : (long)ceil(a);
        long k1 = b >= (double)(n - 1) ? n - 1 : (long)floor(b);
        if (k1 >= k0)
            c += k1 - k0 + 1;
    }
    return c;
}

int an_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

/* ---------------------------------------------------------------- prisms */

static bool bbox2_contains(const mg_bbox2 *b, double x, double y)
{
    return x >= b->minx && x <= b->maxx && y >= b->miny && y <= b->maxy;
}

bool an_prism_contains(const mg_prism *pr, mg_vec3 q)
{
    mg_vec3 l = mg_frame_to_local(&pr->frame, q);
    if (l.z < pr->zlo || l.z > pr->zhi)
        return false;
    if (!bbox2_contains(&pr->bbox, l.x, l.y))
        return false;
    return mg_shape_contains(&pr->shape, (mg_vec2){l.x, l.y});
}

/* Does the 2D line p + t d miss the box? */
static bool line_misses_bbox(const mg_bbox2 *b, mg_vec2 p, mg_vec2 d)
{
    if (b->minx > b->maxx)
        return true;
    /* signed distances of the corners to the line must not all have one sign */
    double s[4];
    double cx[4] = {b->minx, b->maxx, b->maxx, b->minx}, cy[4] = {b->miny, b->miny, b->maxy, b->maxy};
    int pos = 0, neg = 0;
    for (int k = 0; k < 4; k++) {
        s[k] = (cx[k] - p.x) * d.y - (cy[k] - p.y) * d.x;
        if (s[k] > 0)
            pos++;
        else if (s[k] < 0)
            neg++;
    }
    return pos == 4 || neg == 4;
}

mg_status an_prism_line(const mg_prism *pr, mg_vec3 p, mg_vec3 d, mg_ivals *out, mg_ivals *tmp,
                        mg_error *err)
{
    mg_ivals_clear(out);
    const mg_frame *f = &pr->frame;
    mg_vec3 q = an_sub3(p, f->origin);
    double X0 = an_dot3(q, f->u), Y0 = an_dot3(q, f->v), Z0 = an_dot3(q, f->n);
    double dX = an_dot3(d, f->u), dY = an_dot3(d, f->v), dZ = an_dot3(d, f->n);
    double dl = sqrt(an_dot3(d, d));
    double t0 = -INFINITY, t1 = INFINITY;
    if (fabs(dZ) <= 1e-13 * dl) {
        if (Z0 < pr->zlo || Z0 > pr->zhi)
            return MG_OK;
    } else {
        double a = (pr->zlo - Z0) / dZ, b = (pr->zhi - Z0) / dZ;
        if (a > b) {
            double s = a;
            a = b;
            b = s;
        }
        t0 = a;
        t1 = b;
        if (isnan(t0))
            t0 = -INFINITY;
        if (isnan(t1))
            t1 = INFINITY;
    }
    double d2 = sqrt(dX * dX + dY * dY);
    if (d2 <= 1e-13 * dl) {
        if (bbox2_contains(&pr->bbox, X0, Y0) && mg_shape_contains(&pr->shape, (mg_vec2){X0, Y0}))
            return mg_ivals_push(out, t0, t1, err);
        return MG_OK;
    }
    if (line_misses_bbox(&pr->bbox, (mg_vec2){X0, Y0}, (mg_vec2){dX, dY}))
        return MG_OK;
    mg_status st = mg_shape_line(&pr->shape, (mg_vec2){X0, Y0}, (mg_vec2){dX, dY}, tmp, err);
    if (st)
        return st;
    for (size_t i = 0; i < tmp->n; i++) {
        double a = fmax(tmp->t[2 * i], t0), b = fmin(tmp->t[2 * i + 1], t1);
        if (b > a) {
            st = mg_ivals_push(out, a, b, err);
            if (st)
                return st;
        }
    }
    return MG_OK;
}

mg_status an_part_line_local(const mg_an_part *p, mg_vec3 q, mg_vec3 d, double tmin, double tmax,
                             mg_ivals *out, mg_ivals *w1, mg_ivals *w2, mg_ivals *w3,
                             mg_error *err)
{
    mg_ivals_clear(out);
    mg_status st = an_prism_line(&p->stock, q, d, w1, w2, err);
    if (st)
        return st;
    /* clip */
    mg_ivals_clear(out);
    for (size_t i = 0; i < w1->n; i++) {
        double a = fmax(w1->t[2 * i], tmin), b = fmin(w1->t[2 * i + 1], tmax);
        if (b > a && (st = mg_ivals_push(out, a, b, err)))
            return st;
    }
    for (size_t c = 0; c < p->ncuts && out->n > 0; c++) {
        st = an_prism_line(&p->cuts[c], q, d, w1, w2, err);
        if (st)
            return st;
        if (w1->n == 0)
            continue;
        st = mg_ivals_combine(out, w1, MG_IV_DIFF, w3, err);
        if (st)
            return st;
        mg_ivals t = *out;
        *out = *w3;
        *w3 = t;
    }
    return MG_OK;
}

mg_status mg_an_part_line(const mg_an_part *p, mg_vec3 p0, mg_vec3 d, double tmin, double tmax,
                          mg_ivals *out, mg_error *err)
{
    mg_vec3 q = mg_xform_apply(&p->inv, p0);
    mg_vec3 dl = an_rot(&p->inv, d);
    mg_ivals w1 = {0}, w2 = {0}, w3 = {0};
    mg_status st = an_part_line_local(p, q, dl, tmin, tmax, out, &w1, &w2, &w3, err);
    mg_ivals_free(&w1);
    mg_ivals_free(&w2);
    mg_ivals_free(&w3);
    return st;
}

bool an_part_contains_local(const mg_an_part *p, mg_vec3 q)
{
    if (!an_prism_contains(&p->stock, q))
        return false;
    for (size_t c = 0; c < p->ncuts; c++)
        if (an_prism_contains(&p->cuts[c], q))
            return false;
    return true;
}

bool mg_an_part_contains(const mg_an_part *p, mg_vec3 world)
{
    return an_part_contains_local(p, mg_xform_apply(&p->inv, world));
}

/* ---------------------------------------------------------------- build */

mg_status an_rect_shape(double x0, double y0, double x1, double y1, mg_shape *out, mg_error *err)
{
    mg_vec2 p[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
    return an_polygon_shape(p, 4, out, err);
}

mg_status an_polygon_shape(const mg_vec2 *pts, size_t n, mg_shape *out, mg_error *err)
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

static mg_status circle_shape(double r, mg_shape *out, mg_error *err)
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

static void prism_free(mg_prism *p)
{
    mg_shape_free(&p->shape);
}

void mg_an_free(mg_an_joint *a)
{
    if (!a)
        return;
    for (size_t i = 0; i < a->nparts; i++) {
        mg_an_part *p = &a->parts[i];
        prism_free(&p->stock);
        for (size_t c = 0; c < p->ncuts; c++)
            prism_free(&p->cuts[c]);
        free(p->cuts);
    }
    free(a->parts);
    free(a);
}

static mg_status build_stock(const mg_stock *s, mg_prism *pr, mg_error *err)
{
    memset(pr, 0, sizeof *pr);
    mg_status st;
    switch (s->kind) {
    case MG_STOCK_BOX:
        pr->frame.origin = s->min;
        pr->frame.u = (mg_vec3){1, 0, 0};
        pr->frame.v = (mg_vec3){0, 1, 0};
        pr->frame.n = (mg_vec3){0, 0, 1};
        pr->zlo = 0;
        pr->zhi = s->max.z - s->min.z;
        st = an_rect_shape(0, 0, s->max.x - s->min.x, s->max.y - s->min.y, &pr->shape, err);
        break;
    case MG_STOCK_CYLINDER:
        st = mg_frame_from_normal(s->base, s->axis, &pr->frame, err);
        if (st)
            return st;
        pr->zlo = 0;
        pr->zhi = s->length;
        st = circle_shape(s->radius, &pr->shape, err);
        break;
    case MG_STOCK_EXTRUDE:
        pr->frame = s->frame;
        pr->zlo = 0;
        pr->zhi = s->height;
        if (!s->profile)
            return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "extruded stock without a profile");
        st = mg_csg_eval(s->profile, &pr->shape, err);
        break;
    default:
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "unknown stock kind");
    }
    if (st)
        return st;
    pr->bbox = mg_shape_bbox(&pr->shape);
    return MG_OK;
}

static mg_status build_cut(const mg_joint *j, const mg_cut *c, double radius, unsigned flags,
                           mg_prism *pr, mg_error *err)
{
    memset(pr, 0, sizeof *pr);
    pr->frame = c->frame;
    pr->zlo = -c->depth;
    pr->zhi = INFINITY;
    if (!c->profile)
        return mg_fail(err, MG_ERR_INPUT, NULL, c->line, c->col, "cut without a profile");
    mg_shape raw = {0};
    mg_status st = mg_csg_eval(c->profile, &raw, err);
    if (st) {
        mg_shape_free(&raw);
        return st;
    }
    double rc = (flags & MG_AN_EXACT) ? 0.0 : mg_cut_radius(j, c, radius);
    if (rc > 0) {
        st = mg_shape_open(&raw, rc, &pr->shape, err);
        mg_shape_free(&raw);
        if (st)
            return st;
    } else {
        pr->shape = raw;
    }
    pr->bbox = mg_shape_bbox(&pr->shape);
    return MG_OK;
}

mg_status mg_an_build(const mg_joint *j, double radius, unsigned flags, double key,
                      mg_an_joint **out, mg_error *err)
{
    *out = NULL;
    mg_an_joint *a = calloc(1, sizeof *a);
    if (!a)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    a->joint = j;
    a->radius = isnan(radius) ? j->tool_radius : radius;
    a->flags = flags;
    a->key = key;
    a->parts = calloc(j->nparts ? j->nparts : 1, sizeof *a->parts);
    if (!a->parts) {
        free(a);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    a->nparts = j->nparts;
    mg_status st = MG_OK;
    for (size_t i = 0; i < j->nparts && !st; i++) {
        const mg_part *src = &j->parts[i];
        mg_an_part *p = &a->parts[i];
        p->src = src;
        p->place = mg_joint_placement(j, i, key);
        p->inv = an_xform_inverse(&p->place);
        mg_stock_bbox(&src->stock, &p->lo, &p->hi);
        st = build_stock(&src->stock, &p->stock, err);
        if (st)
            break;
        p->cuts = calloc(src->ncuts ? src->ncuts : 1, sizeof *p->cuts);
        if (!p->cuts) {
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            break;
        }
        p->ncuts = src->ncuts;
        for (size_t c = 0; c < src->ncuts && !st; c++)
            st = build_cut(j, &src->cuts[c], radius, flags, &p->cuts[c], err);
        if (st && err && err->msg[0] && src->name) {
            /* name the part and cut in the message */
            char m[sizeof err->msg];
            int k = snprintf(m, sizeof m, "part %.200s: ", src->name);
            if (k > 0 && (size_t)k < sizeof m) {
                size_t room = sizeof m - (size_t)k - 1, ml = strlen(err->msg);
                if (ml > room)
                    ml = room;
                memcpy(m + k, err->msg, ml);
                m[(size_t)k + ml] = 0;
                memcpy(err->msg, m, sizeof m);
            }
        }
    }
    if (st) {
        mg_an_free(a);
        return st;
    }
    *out = a;
    return MG_OK;
}
