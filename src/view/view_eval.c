/* The viewer's questions to the evaluated joint (src/view/view_eval.h). */
#include "view_eval.h"

#include "migumi/eval.h"
#include "migumi/solid.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct vw_joint {
    const mg_joint *j;
    mg_eval *e;
};

mg_status vw_check_radius(double r, mg_error *err)
{
    return mg_eval_check_radius(r, "bit radius", err);
}

mg_status vw_joint_build(const mg_joint *j, double radius, bool design, vw_joint **out, mg_error *err)
{
    *out = NULL;
    vw_joint *v = calloc(1, sizeof *v);
    if (!v)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (viewer)");
    v->j = j;
    mg_eval_opts o = mg_eval_opts_default();
    o.radius = radius;
    o.mode = design ? MG_CUTS_DESIGN : MG_CUTS_AS_WRITTEN;
    mg_status st = mg_eval_build(j, &o, &v->e, err);
    if (st) {
        vw_joint_free(v);
        return st;
    }
    *out = v;
    return MG_OK;
}

void vw_joint_free(vw_joint *v)
{
    if (!v)
        return;
    mg_eval_free(v->e);
    free(v);
}

void vw_explode_offsets(const vw_joint *v, mg_vec3 *out)
{
    mg_eval_explode_offsets(v->e, 1.0, out);
}

mg_status vw_evaluate(const mg_joint *model, const vw_joint *design, double r, const mg_coupling_opts *co,
                      mg_model_eval *out, mg_error *err)
{
    return mg_evaluate_model(model, design->e, r, co, false, out, err);
}

mg_status vw_millability(const vw_joint *v, double r, mg_mill_report *out, mg_error *err)
{
    return mg_millability(v->e, r, 0, out, err);
}

mg_status vw_mill_path(const vw_joint *v, size_t part, size_t cut, double r, double tol, vw_poly *out,
                       mg_error *err)
{
    if (!(r > 0))
        return MG_OK;
    const mg_prism *c = &v->e->parts[part].cuts[cut];
    mg_shape path = {0};
    mg_status st = mg_shape_mill_path(&c->shape, r, &path, err);
    if (!st) /* the bit's centre runs at the cut's floor */
        st = vw_poly_add_shape(out, &path, &c->frame, c->zlo, tol, err);
    mg_shape_free(&path);
    return st;
}

mg_status vw_part_mesh(const vw_joint *v, size_t part, int res, double **verts, size_t *nv, uint32_t **tris,
                       size_t *nt, mg_error *err)
{
    mg_mesh m;
    mg_mesh_init(&m);
    mg_mesh_opts o = {.resolution = res};
    mg_status st = mg_eval_part_mesh(&v->e->parts[part], &o, &m, NULL, err);
    if (st) {
        mg_mesh_free(&m);
        return st;
    }
    *verts = m.v;
    *nv = m.nv;
    *tris = m.t;
    *nt = m.nt;
    return MG_OK;
}

mg_status vw_section(const vw_joint *v, size_t part, const mg_frame *f, mg_shape *out, mg_error *err)
{
    return mg_eval_part_section(&v->e->parts[part], f, 0, out, err);
}

mg_status vw_bool(const mg_shape *a, const mg_shape *b, mg_boolop op, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    bool ea = a->n == 0, eb = b->n == 0;
    if (op == MG_BOOL_INTERSECTION && (ea || eb))
        return MG_OK;
    if (op == MG_BOOL_DIFFERENCE && ea)
        return MG_OK;
    if (eb && op != MG_BOOL_INTERSECTION)
        return mg_shape_copy(out, a, err);
    if (ea)
        return mg_shape_copy(out, b, err); /* union, xor */
    return mg_shape_boolean(a, b, op, out, err);
}

mg_frame vw_axis_frame(int axis, double c)
{
    mg_vec3 e[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    mg_frame f;
    f.n = e[axis];
    f.u = e[(axis + 1) % 3];
    f.v = e[(axis + 2) % 3];
    f.origin = mg_v3_scale(f.n, c);
    return f;
}

void vw_slabs_free(vw_slabs *s)
{
    free(s->z);
    memset(s, 0, sizeof *s);
}

static int axis_of(mg_vec3 n)
{
    for (int k = 0; k < 3; k++)
        if (fabs(mg_v3_get(n, k)) > 1.0 - 1e-9)
            return k;
    return -1;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Whether a stock is constant along axis (its sections do not change). */
static bool stock_prismatic(const mg_stock *s, int axis)
{
    if (s->kind == MG_STOCK_BOX)
        return true;
    if (s->kind == MG_STOCK_CYLINDER)
        return axis_of(s->axis) == axis;
    return axis_of(s->frame.n) == axis;
}

/* A list of coordinates with room for all (counted beforehand). */
typedef struct zlist {
    double *z;
    size_t n;
} zlist;

static void zpush(zlist *l, double z)
{
    l->z[l->n++] = z;
}

static size_t joint_cuts(const mg_joint *j)
{
    size_t n = 0;
    for (size_t i = 0; i < j->nparts; i++)
        n += j->parts[i].ncuts;
    return n;
}

/* Count cuts facing each axis; collect the planes and floors of those facing `axis`
 * (ev has room for two per cut). */
static void joint_events(const mg_joint *j, int axis, int count[3], bool *exact, zlist *ev)
{
    for (size_t i = 0; i < j->nparts; i++) {
        const mg_part *p = &j->parts[i];
        *exact = *exact && stock_prismatic(&p->stock, axis);
        for (size_t k = 0; k < p->ncuts; k++) {
            const mg_cut *c = &p->cuts[k];
            int a = axis_of(c->frame.n);
            if (a >= 0)
                count[a]++;
            if (axis < 0)
                continue;
            if (a != axis) {
                *exact = false;
                continue;
            }
            double z0 = mg_v3_get(c->frame.origin, axis);
            zpush(ev, z0);
            zpush(ev, z0 - c->depth * mg_v3_get(c->frame.n, axis));
        }
    }
}

static void plan_events(const mg_joint *d, const mg_view_method *m, size_t nm, int axis, int count[3], bool *exact,
                        zlist *ev)
{
    joint_events(d, axis, count, exact, ev);
    for (size_t k = 0; k < nm; k++)
        if (m[k].model)
            joint_events(m[k].model, axis, count, exact, ev);
}

/* Sorted events -> slab boundaries in [lo, hi], intervals split to at most `step` when
 * the sections vary inside them. */
static void plan_bounds(const zlist *ev, double lo, double hi, double step, bool exact, zlist *z)
{
    double tol = 1e-6 * fmax(1.0, hi - lo);
    for (size_t i = 0; i < ev->n; i++) {
        double e = fmin(fmax(ev->z[i], lo), hi);
        if (z->n && e <= z->z[z->n - 1] + tol)
            continue;
        int pieces = (!exact && z->n) ? (int)ceil((e - z->z[z->n - 1]) / step - 1e-9) : 1;
        double a = z->n ? z->z[z->n - 1] : e;
        for (int k = 1; k < pieces; k++)
            zpush(z, a + (e - a) * k / pieces);
        zpush(z, e);
    }
}

mg_status vw_slabs_plan(const mg_joint *design, const mg_view_method *m, size_t nm, int min_slabs,
                        vw_slabs *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    min_slabs = min_slabs > 0 ? min_slabs : 1;
    size_t nev = 2 * (joint_cuts(design) + design->nparts);
    for (size_t k = 0; k < nm; k++)
        nev += m[k].model ? 2 * joint_cuts(m[k].model) : 0;
    /* every interval gets at most len / step + 1 pieces: min_slabs + nev in all */
    zlist ev = {malloc(nev * sizeof(double)), 0}, z = {malloc((nev + (size_t)min_slabs + 1) * sizeof(double)), 0};
    if (!ev.z || !z.z) {
        free(ev.z);
        free(z.z);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (viewer slabs)");
    }
    int count[3] = {0, 0, 0}, axis = 2;
    bool exact = true;
    plan_events(design, m, nm, -1, count, &exact, &ev);
    for (int k = 0; k < 3; k++)
        if (count[k] > count[axis])
            axis = k;
    exact = true;
    plan_events(design, m, nm, axis, count, &exact, &ev);
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < design->nparts; i++) {
        mg_vec3 a, b;
        mg_stock_bbox(&design->parts[i].stock, &a, &b);
        lo = fmin(lo, mg_v3_get(a, axis));
        hi = fmax(hi, mg_v3_get(b, axis));
        zpush(&ev, mg_v3_get(a, axis));
        zpush(&ev, mg_v3_get(b, axis));
    }
    qsort(ev.z, ev.n, sizeof *ev.z, cmp_double);
    plan_bounds(&ev, lo, hi, (hi - lo) / min_slabs, exact, &z);
    free(ev.z);
    if (z.n < 2) {
        free(z.z);
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "the joint has no extent to show");
    }
    out->axis = axis;
    out->z = z.z;
    out->n = z.n - 1;
    return MG_OK;
}

static mg_status union_sections(const vw_joint *v, const mg_frame *f, mg_shape *acc, mg_shape *parts,
                                mg_error *err)
{
    memset(acc, 0, sizeof *acc);
    mg_status st = MG_OK;
    for (size_t i = 0; i < v->j->nparts && !st; i++) {
        st = vw_section(v, i, f, &parts[i], err);
        mg_shape u = {0};
        if (!st)
            st = vw_bool(acc, &parts[i], MG_BOOL_UNION, &u, err);
        mg_shape_free(acc);
        *acc = u;
    }
    return st;
}

mg_status vw_design_unions(const vw_joint *design, const vw_slabs *s, mg_shape **out, mg_error *err)
{
    size_t np = design->j->nparts;
    *out = calloc(s->n ? s->n : 1, sizeof **out);
    mg_shape *parts = calloc(np, sizeof *parts);
    mg_status st = *out && parts ? MG_OK : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (viewer)");
    for (size_t k = 0; k < s->n && !st; k++) {
        mg_frame f = vw_axis_frame(s->axis, 0.5 * (s->z[k] + s->z[k + 1]));
        st = union_sections(design, &f, &(*out)[k], parts, err);
        for (size_t i = 0; i < np; i++)
            mg_shape_free(&parts[i]);
    }
    free(parts);
    return st;
}

mg_status vw_slab_regions(const vw_joint *v, const vw_slabs *s, size_t k, const mg_shape *design_union,
                          mg_shape *overlap, mg_shape *gap, mg_error *err)
{
    size_t np = v->j->nparts;
    memset(overlap, 0, sizeof *overlap);
    memset(gap, 0, sizeof *gap);
    mg_shape *parts = calloc(np, sizeof *parts), all = {0};
    if (!parts)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (viewer)");
    mg_frame f = vw_axis_frame(s->axis, 0.5 * (s->z[k] + s->z[k + 1]));
    mg_status st = union_sections(v, &f, &all, parts, err);
    for (size_t a = 0; a < np && !st; a++)
        for (size_t b = a + 1; b < np && !st; b++) {
            mg_shape both = {0}, u = {0};
            st = vw_bool(&parts[a], &parts[b], MG_BOOL_INTERSECTION, &both, err);
            if (!st)
                st = vw_bool(overlap, &both, MG_BOOL_UNION, &u, err);
            mg_shape_free(&both);
            mg_shape_free(overlap);
            *overlap = u;
        }
    if (!st)
        st = vw_bool(design_union, &all, MG_BOOL_DIFFERENCE, gap, err);
    for (size_t i = 0; i < np; i++)
        mg_shape_free(&parts[i]);
    free(parts);
    mg_shape_free(&all);
    return st;
}
