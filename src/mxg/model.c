/* The joint model: construction, frames, rigid placements, comparison. */
#include "migumi/mxg.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

mg_joint *mg_joint_new(void)
{
    mg_joint *j = calloc(1, sizeof *j);
    if (j)
        j->tool_radius = MG_DEFAULT_TOOL_RADIUS;
    return j;
}

static void stock_free(mg_stock *s)
{
    mg_csg_free(s->profile);
    s->profile = NULL;
}

void mg_joint_free(mg_joint *j)
{
    if (!j)
        return;
    free(j->meta.name);
    free(j->meta.japanese);
    free(j->meta.family);
    free(j->meta.source);
    free(j->meta.description);
    for (size_t i = 0; i < j->nparts; i++) {
        mg_part *p = &j->parts[i];
        free(p->name);
        stock_free(&p->stock);
        for (size_t k = 0; k < p->ncuts; k++) {
            free(p->cuts[k].name);
            mg_csg_free(p->cuts[k].profile);
        }
        free(p->cuts);
    }
    free(j->parts);
    for (size_t i = 0; i < j->nstates; i++)
        free(j->states[i].moves);
    free(j->states);
    for (size_t i = 0; i < j->nparams; i++)
        free(j->params[i].name);
    free(j->params);
    free(j);
}

static double dot3(mg_vec3 a, mg_vec3 b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

static mg_vec3 cross3(mg_vec3 a, mg_vec3 b)
{
    mg_vec3 r = {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
    return r;
}

static mg_vec3 scale3(mg_vec3 a, double s)
{
    mg_vec3 r = {a.x * s, a.y * s, a.z * s};
    return r;
}

mg_status mg_frame_from_normal(mg_vec3 origin, mg_vec3 normal, mg_frame *out, mg_error *err)
{
    if (!isfinite(normal.x) || !isfinite(normal.y) || !isfinite(normal.z))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "normal has a NaN or infinite component");
    if (!isfinite(origin.x) || !isfinite(origin.y) || !isfinite(origin.z))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "origin has a NaN or infinite component");
    double len = sqrt(dot3(normal, normal));
    if (!(len > 1e-300) || !isfinite(len))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "normal is zero");
    mg_vec3 n = scale3(normal, 1.0 / len);
    /* MiGumi's LocalHFCoord: auxiliary axis +Z unless the normal is nearly +-Z. */
    mg_vec3 aux = fabs(n.z) < 0.999 ? (mg_vec3){0, 0, 1} : (mg_vec3){1, 0, 0};
    mg_vec3 u = cross3(aux, n);
    u = scale3(u, 1.0 / sqrt(dot3(u, u)));
    mg_vec3 v = cross3(n, u);
    v = scale3(v, 1.0 / sqrt(dot3(v, v)));
    out->origin = origin;
    out->u = u;
    out->v = v;
    out->n = n;
    return MG_OK;
}

mg_vec3 mg_frame_to_world(const mg_frame *f, double x, double y, double z)
{
    mg_vec3 p = {f->origin.x + x * f->u.x + y * f->v.x + z * f->n.x,
                 f->origin.y + x * f->u.y + y * f->v.y + z * f->n.y,
                 f->origin.z + x * f->u.z + y * f->v.z + z * f->n.z};
    return p;
}

mg_vec3 mg_frame_to_local(const mg_frame *f, mg_vec3 p)
{
    mg_vec3 q = {p.x - f->origin.x, p.y - f->origin.y, p.z - f->origin.z};
    mg_vec3 r = {dot3(q, f->u), dot3(q, f->v), dot3(q, f->n)};
    return r;
}

mg_xform mg_xform_identity(void)
{
    mg_xform x;
    memset(&x, 0, sizeof x);
    x.rot[0][0] = x.rot[1][1] = x.rot[2][2] = 1.0;
    return x;
}

mg_xform mg_xform_compose(const mg_xform *outer, const mg_xform *inner)
{
    mg_xform r;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            double s = 0;
            for (int m = 0; m < 3; m++)
                s += outer->rot[i][m] * inner->rot[m][k];
            r.rot[i][k] = s;
        }
    r.t = mg_xform_apply(outer, inner->t);
    return r;
}

mg_vec3 mg_xform_apply(const mg_xform *x, mg_vec3 p)
{
    mg_vec3 r = {x->rot[0][0] * p.x + x->rot[0][1] * p.y + x->rot[0][2] * p.z + x->t.x,
                 x->rot[1][0] * p.x + x->rot[1][1] * p.y + x->rot[1][2] * p.z + x->t.y,
                 x->rot[2][0] * p.x + x->rot[2][1] * p.y + x->rot[2][2] * p.z + x->t.z};
    return r;
}

bool mg_xform_is_identity(const mg_xform *x, double tol)
{
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            if (fabs(x->rot[i][k] - (i == k ? 1.0 : 0.0)) > tol)
                return false;
    return fabs(x->t.x) <= tol && fabs(x->t.y) <= tol && fabs(x->t.z) <= tol;
}

mg_xform mg_joint_placement(const mg_joint *j, size_t part, double key)
{
    for (size_t s = 0; s < j->nstates; s++) {
        if (j->states[s].key != key)
            continue;
        for (size_t m = 0; m < j->states[s].nmoves; m++)
            if (j->states[s].moves[m].part == part)
                return j->states[s].moves[m].x;
    }
    return mg_xform_identity();
}

double mg_cut_radius(const mg_joint *j, const mg_cut *c, double radius_in_force)
{
    if (!isnan(c->radius))
        return c->radius;
    if (!isnan(radius_in_force))
        return radius_in_force;
    return j->tool_radius;
}

long mg_joint_find_part(const mg_joint *j, const char *name)
{
    for (size_t i = 0; i < j->nparts; i++)
        if (j->parts[i].name && strcmp(j->parts[i].name, name) == 0)
            return (long)i;
    return -1;
}

static void bbox3_add(mg_vec3 *lo, mg_vec3 *hi, mg_vec3 p)
{
    lo->x = fmin(lo->x, p.x);
    lo->y = fmin(lo->y, p.y);
    lo->z = fmin(lo->z, p.z);
    hi->x = fmax(hi->x, p.x);
    hi->y = fmax(hi->y, p.y);
    hi->z = fmax(hi->z, p.z);
}

void mg_stock_bbox(const mg_stock *s, mg_vec3 *lo, mg_vec3 *hi)
{
    *lo = (mg_vec3){INFINITY, INFINITY, INFINITY};
    *hi = (mg_vec3){-INFINITY, -INFINITY, -INFINITY};
    switch (s->kind) {
    case MG_STOCK_BOX:
        *lo = s->min;
        *hi = s->max;
        return;
    case MG_STOCK_CYLINDER: {
        /* Exact box of a cylinder: along each world axis the disc extends r*sqrt(1 - a_i^2). */
        mg_vec3 a = s->axis;
        mg_vec3 top = {s->base.x + a.x * s->length, s->base.y + a.y * s->length, s->base.z + a.z * s->length};
        mg_vec3 e = {s->radius * sqrt(fmax(0.0, 1 - a.x * a.x)), s->radius * sqrt(fmax(0.0, 1 - a.y * a.y)),
                     s->radius * sqrt(fmax(0.0, 1 - a.z * a.z))};
        mg_vec3 ends[2] = {s->base, top};
        for (int i = 0; i < 2; i++) {
            bbox3_add(lo, hi, (mg_vec3){ends[i].x - e.x, ends[i].y - e.y, ends[i].z - e.z});
            bbox3_add(lo, hi, (mg_vec3){ends[i].x + e.x, ends[i].y + e.y, ends[i].z + e.z});
        }
        return;
    }
    case MG_STOCK_EXTRUDE: {
        mg_bbox2 b = mg_csg_bbox(s->profile);
        if (!(b.minx <= b.maxx) || !isfinite(b.minx) || !isfinite(b.maxx))
            return;
        for (int c = 0; c < 8; c++) {
            double x = (c & 1) ? b.maxx : b.minx, y = (c & 2) ? b.maxy : b.miny;
            double z = (c & 4) ? s->height : 0.0;
            bbox3_add(lo, hi, mg_frame_to_world(&s->frame, x, y, z));
        }
        return;
    }
    }
}

/* ---- equality, for round-trip tests ---- */

#define WHY(...) (snprintf(why, whycap, __VA_ARGS__), false)

static bool num_eq(double a, double b, double tol)
{
    if (isnan(a) || isnan(b))
        return isnan(a) && isnan(b);
    return fabs(a - b) <= tol;
}

static bool vec_eq(mg_vec3 a, mg_vec3 b, double tol)
{
    return num_eq(a.x, b.x, tol) && num_eq(a.y, b.y, tol) && num_eq(a.z, b.z, tol);
}

static bool frame_eq(const mg_frame *a, const mg_frame *b, double tol)
{
    return vec_eq(a->origin, b->origin, tol) && vec_eq(a->u, b->u, tol) && vec_eq(a->v, b->v, tol) &&
           vec_eq(a->n, b->n, tol);
}

static bool str_eq(const char *a, const char *b)
{
    if (!a || !b)
        return (!a || !*a) && (!b || !*b);
    return strcmp(a, b) == 0;
}

static bool stock_eq(const mg_stock *a, const mg_stock *b, double tol)
{
    if (a->kind != b->kind)
        return false;
    switch (a->kind) {
    case MG_STOCK_BOX:
        return vec_eq(a->min, b->min, tol) && vec_eq(a->max, b->max, tol);
    case MG_STOCK_CYLINDER:
        return vec_eq(a->base, b->base, tol) && vec_eq(a->axis, b->axis, tol) &&
               num_eq(a->radius, b->radius, tol) && num_eq(a->length, b->length, tol);
    case MG_STOCK_EXTRUDE:
        return frame_eq(&a->frame, &b->frame, tol) && num_eq(a->height, b->height, tol) &&
               mg_csg_equal(a->profile, b->profile, tol);
    }
    return false;
}

bool mg_joint_equal(const mg_joint *a, const mg_joint *b, double tol, char *why, size_t whycap)
{
    char dummy[8];
    if (!why) {
        why = dummy;
        whycap = sizeof dummy;
    }
    if (!str_eq(a->meta.name, b->meta.name))
        return WHY("joint names differ");
    if (!str_eq(a->meta.japanese, b->meta.japanese) || !str_eq(a->meta.family, b->meta.family) ||
        !str_eq(a->meta.source, b->meta.source) || !str_eq(a->meta.description, b->meta.description))
        return WHY("joint metadata differs");
    if (!num_eq(a->tool_radius, b->tool_radius, tol))
        return WHY("tool radius %.17g vs %.17g", a->tool_radius, b->tool_radius);
    if ((a->nbits > 1 || b->nbits > 1) && a->nbits != b->nbits)
        return WHY("%zu bits vs %zu", a->nbits, b->nbits);
    for (size_t k = 1; k < a->nbits && a->nbits == b->nbits && k < MG_MAX_BITS; k++)
        if (!num_eq(a->bits[k], b->bits[k], tol))
            return WHY("bit %zu: %.17g vs %.17g", k + 1, a->bits[k], b->bits[k]);
    if (a->nparts != b->nparts)
        return WHY("part count %zu vs %zu", a->nparts, b->nparts);
    for (size_t i = 0; i < a->nparts; i++) {
        const mg_part *p = &a->parts[i], *q = &b->parts[i];
        if (!str_eq(p->name, q->name))
            return WHY("part %zu name '%s' vs '%s'", i, p->name, q->name);
        if (!stock_eq(&p->stock, &q->stock, tol))
            return WHY("part '%s': stock differs", p->name);
        if (p->allow_end_grain != q->allow_end_grain)
            return WHY("part '%s': end grain allowed in one only", p->name);
        if (p->ncuts != q->ncuts)
            return WHY("part '%s': cut count %zu vs %zu", p->name, p->ncuts, q->ncuts);
        for (size_t k = 0; k < p->ncuts; k++) {
            const mg_cut *c = &p->cuts[k], *d = &q->cuts[k];
            if (!str_eq(c->name, d->name))
                return WHY("part '%s': cut %zu name '%s' vs '%s'", p->name, k, c->name, d->name);
            if (!frame_eq(&c->frame, &d->frame, tol))
                return WHY("cut %s/%s: frame differs", p->name, c->name);
            if (!num_eq(c->depth, d->depth, tol))
                return WHY("cut %s/%s: depth %.17g vs %.17g", p->name, c->name, c->depth, d->depth);
            if (!num_eq(c->radius, d->radius, tol))
                return WHY("cut %s/%s: radius differs", p->name, c->name);
            if (!mg_csg_equal(c->profile, d->profile, tol))
                return WHY("cut %s/%s: profile differs", p->name, c->name);
        }
    }
    if (a->nstates != b->nstates)
        return WHY("state count %zu vs %zu", a->nstates, b->nstates);
    for (size_t s = 0; s < a->nstates; s++) {
        const mg_state *x = &a->states[s], *y = &b->states[s];
        if (!num_eq(x->key, y->key, tol))
            return WHY("state %zu key %.17g vs %.17g", s, x->key, y->key);
        /* Compare placements part by part, whatever order they were listed in. */
        for (size_t p = 0; p < a->nparts; p++) {
            mg_xform xa = mg_joint_placement(a, p, x->key), xb = mg_joint_placement(b, p, y->key);
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++)
                    if (!num_eq(xa.rot[r][c], xb.rot[r][c], tol))
                        return WHY("state %.17g part '%s': rotation differs", x->key, a->parts[p].name);
            if (!vec_eq(xa.t, xb.t, tol))
                return WHY("state %.17g part '%s': translation differs", x->key, a->parts[p].name);
        }
    }
    return true;
}

void mg_part_unique_cut_name(const mg_part *p, const char *base, char *out, size_t cap)
{
    snprintf(out, cap, "%s", base);
    for (int k = 2; k < 10000; k++) {
        bool clash = false;
        for (size_t c = 0; c < p->ncuts && !clash; c++)
            clash = p->cuts[c].name && strcmp(p->cuts[c].name, out) == 0;
        if (!clash)
            return;
        snprintf(out, cap, "%s_%d", base, k);
    }
}

mg_status mg_part_add_cut(mg_part *p, const mg_frame *frame, double depth, double radius, const char *name,
                          mg_csg *profile, mg_error *err)
{
    char *nm = mg_strdup(name);
    mg_cut *nc = nm ? realloc(p->cuts, (p->ncuts + 1) * sizeof *nc) : NULL;
    if (!nc) {
        free(nm);
        mg_csg_free(profile);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    p->cuts = nc;
    mg_cut *c = &p->cuts[p->ncuts++];
    memset(c, 0, sizeof *c);
    c->frame = *frame;
    c->depth = depth;
    c->radius = radius;
    c->profile = profile;
    c->name = nm;
    return MG_OK;
}

mg_status mg_cut_wrap_open(mg_cut *c, double r, mg_error *err)
{
    mg_csg *o = mg_csg_new(MG_CSG_OPEN);
    if (!o)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    o->amount = r;
    o->line = c->profile ? c->profile->line : 0;
    o->col = c->profile ? c->profile->col : 0;
    mg_status st = mg_csg_add_kid(o, c->profile, err);
    if (st) {
        o->nkids = 0;
        mg_csg_free(o);
        return st;
    }
    c->profile = o;
    return MG_OK;
}

mg_vec3 mg_xform_rotate(const mg_xform *x, mg_vec3 p)
{
    return (mg_vec3){x->rot[0][0] * p.x + x->rot[0][1] * p.y + x->rot[0][2] * p.z,
                     x->rot[1][0] * p.x + x->rot[1][1] * p.y + x->rot[1][2] * p.z,
                     x->rot[2][0] * p.x + x->rot[2][1] * p.y + x->rot[2][2] * p.z};
}

mg_xform mg_xform_inverse(const mg_xform *x)
{
    mg_xform r;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            r.rot[i][k] = x->rot[k][i];
    mg_vec3 t = mg_xform_rotate(&r, x->t);
    r.t = (mg_vec3){-t.x, -t.y, -t.z};
    return r;
}

mg_frame mg_frame_xform(const mg_xform *x, const mg_frame *f)
{
    mg_frame w;
    w.origin = mg_xform_apply(x, f->origin);
    w.u = mg_xform_rotate(x, f->u);
    w.v = mg_xform_rotate(x, f->v);
    w.n = mg_xform_rotate(x, f->n);
    return w;
}

void mg_stock_extent(const mg_stock *s, const mg_frame *f, double *ztop, double *zbot)
{
    mg_vec3 lo, hi;
    mg_stock_bbox(s, &lo, &hi);
    *ztop = -INFINITY;
    *zbot = INFINITY;
    for (int k = 0; k < 8; k++) {
        mg_vec3 c = {(k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z};
        double z = mg_frame_to_local(f, c).z;
        *ztop = fmax(*ztop, z);
        *zbot = fmin(*zbot, z);
    }
}

bool mg_stock_end_grain(const mg_stock *s, mg_vec3 n)
{
    if (s->kind != MG_STOCK_BOX)
        return false;
    double e[3] = {s->max.x - s->min.x, s->max.y - s->min.y, s->max.z - s->min.z};
    double nv[3] = {n.x, n.y, n.z};
    int ax = 0;
    for (int k = 1; k < 3; k++)
        if (e[k] > e[ax])
            ax = k;
    for (int k = 0; k < 3; k++)
        if (k != ax && e[k] >= e[ax] * (1.0 - 1e-6))
            return false; /* no unique longest side: no grain */
    double len = sqrt(dot3(n, n));
    return len > 0.0 && fabs(nv[ax]) > 0.75 * len;
}

static bool unit_equal(mg_vec3 a, mg_vec3 b)
{
    double la = sqrt(dot3(a, a)), lb = sqrt(dot3(b, b));
    return la > 0.0 && lb > 0.0 && dot3(a, b) / (la * lb) > 1.0 - 1e-6;
}

size_t mg_part_setups(const mg_part *p)
{
    size_t n = 0;
    for (size_t c = 0; c < p->ncuts; c++) {
        bool seen = false;
        for (size_t q = 0; q < c && !seen; q++)
            seen = unit_equal(p->cuts[q].frame.n, p->cuts[c].frame.n);
        n += !seen;
    }
    return n;
}
