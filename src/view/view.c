/* migumi view: the self-contained HTML viewer (include/migumi/view.h, docs/viewer.md). */
#include "migumi/view.h"

#include "assets.h"
#include "view_data.h"
#include "view_eval.h"

#include "migumi/analysis.h"
#include "migumi/optimize.h"
#include "migumi/render.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

mg_view_opts mg_view_opts_default(void)
{
    return (mg_view_opts){.radius = NAN, .key = 0, .resolution = 0, .slabs = 0, .sections = 0,
                          .flatten = 0, .title = NULL};
}

const char *mg_view_asset(const char *name)
{
    for (const mg_view_asset_entry *e = vw_asset_table; e->name; e++)
        if (!strcmp(e->name, name))
            return e->data;
    return NULL;
}

mg_status mg_view_method_model(const mg_joint *j, const char *name, double r, mg_joint **out, mg_error *err)
{
    *out = NULL;
    if (isnan(r))
        r = j->tool_radius;
    if (!strcmp(name, "optimised") || !strcmp(name, "optimized")) {
        if (!(r > 0))
            return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "method '%s' needs a bit radius > 0", name);
        mg_opt_options o;
        mg_opt_options_default(&o);
        mg_joint_opt_report rep;
        return mg_joint_optimize(j, r, "flip", &o, out, &rep, err);
    }
    mg_method m;
    if (!mg_method_parse(name, &m))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0,
                       "unknown method '%s' (design, mo, odf, dogbone, tbone or optimised)", name);
    return mg_baseline(j, m, r, out, err);
}

/* ------------------------------------------------------------------ the page */

#define VW_SLIVER 0.01 /* mm: regions thinner than this on average are not drawn */

typedef struct view_ctx {
    const mg_joint *design;
    const mg_view_opts *o;
    double radius, tol;
    vw_qbox q, stock;      /* the quantisation box; the stocks' box (assembled) */
    vw_joint *dj;          /* the design at r = 0 */
    vw_slabs slabs;        /* overlap / gap slab layout, shared by every method */
    mg_shape *design_union;/* per slab: union of the design parts' sections */
} view_ctx;

/* [v0,v1,...] */
static void put_nums(mg_buf *b, const double *v, size_t n)
{
    mg_buf_append(b, "[", 1);
    for (size_t i = 0; i < n; i++) {
        if (i)
            mg_buf_append(b, ",", 1);
        vw_json_num(b, v[i]);
    }
    mg_buf_append(b, "]", 1);
}

/* The rotation's rows, then the translation. */
static void put_xform(mg_buf *b, const mg_xform *x)
{
    double v[12];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            v[3 * r + c] = x->rot[r][c];
    v[9] = x->t.x;
    v[10] = x->t.y;
    v[11] = x->t.z;
    put_nums(b, v, 12);
}

static void put_vec(mg_buf *b, mg_vec3 v)
{
    double a[3] = {v.x, v.y, v.z};
    put_nums(b, a, 3);
}

/* `key` (with its separator and colon) then a number. */
static void put_field(mg_buf *b, const char *key, double v)
{
    mg_buf_append(b, key, strlen(key));
    vw_json_num(b, v);
}

/* Parts, colours, assembly states and explode offsets (method-independent). */
static mg_status put_joint(view_ctx *c, mg_buf *b, mg_error *err)
{
    const mg_joint *j = c->design;
    mg_buf_append(b, "\"parts\":[", 9);
    for (size_t i = 0; i < j->nparts; i++) {
        char hex[8];
        mg_part_color_hex(i, hex);
        mg_buf_printf(b, "%s{\"name\":", i ? "," : "");
        vw_json_str(b, j->parts[i].name);
        mg_buf_printf(b, ",\"color\":\"%s\"}", hex);
    }
    mg_buf_append(b, "],\"states\":[", 12);
    for (size_t s = 0; s <= j->nstates; s++) {
        double key = s ? j->states[s - 1].key : 0.0;
        mg_buf_printf(b, "%s{\"key\":", s ? "," : "");
        vw_json_num(b, key);
        mg_buf_append(b, ",\"place\":[", 10);
        for (size_t i = 0; i < j->nparts; i++) {
            mg_xform x = mg_joint_placement(j, i, key);
            if (i)
                mg_buf_append(b, ",", 1);
            put_xform(b, &x);
        }
        mg_buf_append(b, "]}", 2);
    }
    mg_vec3 *off = calloc(j->nparts ? j->nparts : 1, sizeof *off);
    if (!off)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (viewer)");
    vw_explode_offsets(c->dj, off);
    mg_buf_append(b, "],\"explode\":[", 13);
    for (size_t i = 0; i < j->nparts; i++) {
        if (i)
            mg_buf_append(b, ",", 1);
        put_vec(b, off[i]);
    }
    free(off);
    mg_buf_append(b, "]", 1);
    return MG_OK;
}

/* Number of distinct tool directions among a part's cuts: a 3-axis router needs one
 * setup per direction. */
static int part_setups(const mg_part *p)
{
    int n = 0;
    for (size_t k = 0; k < p->ncuts; k++) {
        bool seen = false;
        for (size_t m = 0; m < k && !seen; m++)
            seen = mg_v3_dot(p->cuts[k].frame.n, p->cuts[m].frame.n) > 1.0 - 1e-6;
        n += !seen;
    }
    return n;
}

/* Per cut: part, name, millable, deviation, tool direction and the bit's path. */
static mg_status put_cuts(view_ctx *c, const mg_joint *model, vw_joint *mj, const mg_mill_report *rep, mg_buf *b,
                          mg_error *err)
{
    mg_status st = MG_OK;
    mg_buf_append(b, "\"cuts\":[", 8);
    for (size_t k = 0; k < rep->ncuts && !st; k++) {
        const mg_cut_mill *cm = &rep->cuts[k];
        const mg_cut *cut = &model->parts[cm->part].cuts[cm->cut];
        mg_buf_printf(b, "%s{\"part\":%zu,\"name\":", k ? "," : "", cm->part);
        vw_json_str(b, cut->name);
        mg_buf_printf(b, ",\"millable\":%s", cm->millable ? "true" : "false");
        put_field(b, ",\"dev\":", cm->max_deviation);
        mg_buf_append(b, ",\"normal\":", 10);
        put_vec(b, cut->frame.n);
        mg_buf_append(b, ",\"path\":", 8);
        vw_poly path = {0};
        st = vw_mill_path(mj, cm->part, cm->cut, mg_cut_radius(model, cut, c->radius), c->tol, &path, err);
        vw_json_poly(b, &path, &c->q);
        vw_poly_free(&path);
        mg_buf_append(b, "}", 1);
    }
    mg_buf_append(b, "]", 1);
    return st;
}

static mg_status put_metrics(view_ctx *c, const mg_joint *model, vw_joint *mj, mg_buf *b, mg_error *err)
{
    mg_model_eval ev;
    /* The exact slice-wise figures are shown (the voxel ones are not: a coarse grid);
     * 3 Gauss-Legendre points per interval instead of 5 agree within 0.03 mm^3 on the
     * bundled joints with oblique cuts and take 40% less time. */
    mg_coupling_opts co = mg_coupling_opts_default();
    co.voxels = 8;
    co.voxel_samples = 1;
    co.gauss = 3;
    mg_status st = vw_evaluate(model, c->dj, c->radius, &co, &ev, err);
    if (st)
        return st;
    mg_mill_report rep;
    memset(&rep, 0, sizeof rep);
    st = vw_millability(mj, c->radius, &rep, err);
    if (st)
        return st;
    put_field(b, "\"metrics\":{\"overlap\":", ev.overlap);
    put_field(b, ",\"gap\":", ev.gap);
    put_field(b, ",\"V\":", ev.violation);
    put_field(b, ",\"D\":", ev.deviation);
    mg_buf_printf(b, ",\"millable\":%s,\"coupled\":%s", rep.millable ? "true" : "false", ev.coupled ? "true" : "false");
    put_field(b, ",\"tau\":", MG_TAU_DEFAULT);
    mg_buf_append(b, "},\"setups\":[", 12);
    for (size_t i = 0; i < model->nparts; i++)
        mg_buf_printf(b, "%s%d", i ? "," : "", part_setups(&model->parts[i]));
    mg_buf_append(b, "],", 2);
    st = put_cuts(c, model, mj, &rep, b, err);
    mg_mill_report_free(&rep);
    return st;
}

static mg_status put_meshes(view_ctx *c, vw_joint *mj, mg_buf *b, mg_error *err)
{
    mg_buf_append(b, ",\"meshes\":[", 11);
    for (size_t i = 0; i < c->design->nparts; i++) {
        double *v = NULL;
        uint32_t *t = NULL;
        size_t nv = 0, nt = 0;
        mg_status st = vw_part_mesh(mj, i, c->o->resolution > 0 ? c->o->resolution : 64, &v, &nv, &t, &nt, err);
        if (!st) {
            if (i)
                mg_buf_append(b, ",", 1);
            vw_json_mesh(b, v, nv, t, nt, &c->q);
        }
        free(v);
        free(t);
        if (st)
            return st;
    }
    mg_buf_append(b, "]", 1);
    return MG_OK;
}

/* A shape on frame f as a loop set. */
static mg_status put_shape(view_ctx *c, const mg_shape *sh, const mg_frame *f, mg_buf *b, mg_error *err)
{
    vw_poly p = {0};
    mg_status st = vw_poly_add_shape(&p, sh, f, 0, c->tol, err);
    vw_json_poly(b, &p, &c->q);
    vw_poly_free(&p);
    return st;
}

/* Sections at ns positions along one axis across the stocks: {"z":[...],"parts":[[loop
 * set per part] per position]}. */
static mg_status put_section_axis(view_ctx *c, vw_joint *mj, int axis, int ns, mg_buf *b, mg_error *err)
{
    double lo = mg_v3_get(c->stock.lo, axis), hi = mg_v3_get(c->stock.hi, axis);
    mg_buf_append(b, "{\"z\":[", 6);
    for (int k = 0; k < ns; k++) {
        mg_buf_append(b, ",", k ? 1 : 0);
        vw_json_num(b, lo + (hi - lo) * (k + 0.5) / ns);
    }
    mg_buf_append(b, "],\"parts\":[", 11);
    mg_status st = MG_OK;
    for (int k = 0; k < ns && !st; k++) {
        mg_frame f = vw_axis_frame(axis, lo + (hi - lo) * (k + 0.5) / ns);
        mg_buf_append(b, k ? ",[" : "[", k ? 2 : 1);
        for (size_t i = 0; i < c->design->nparts && !st; i++) {
            mg_shape s = {0};
            st = vw_section(mj, i, &f, &s, err);
            mg_buf_append(b, ",", i ? 1 : 0);
            if (!st)
                st = put_shape(c, &s, &f, b, err);
            mg_shape_free(&s);
        }
        mg_buf_append(b, "]", 1);
    }
    mg_buf_append(b, "]}", 2);
    return st;
}

static mg_status put_sections(view_ctx *c, vw_joint *mj, mg_buf *b, mg_error *err)
{
    int ns = c->o->sections > 0 ? c->o->sections : 24;
    mg_status st = MG_OK;
    mg_buf_append(b, ",\"sections\":[", 13);
    for (int axis = 0; axis < 3 && !st; axis++) {
        mg_buf_append(b, ",", axis ? 1 : 0);
        st = put_section_axis(c, mj, axis, ns, b, err);
    }
    mg_buf_append(b, "]", 1);
    return st;
}

/* Drop loops thinner than `thick` on average (2 area / perimeter): slivers where two
 * exact faces coincide up to rounding, invisible in the metrics (far below 0.1 mm^3)
 * but drawn as lines in the page. */
static void drop_slivers(mg_shape *s, double thick)
{
    size_t keep = 0;
    for (size_t i = 0; i < s->n; i++) {
        double a = fabs(mg_loop_signed_area(&s->loops[i])), per = mg_loop_perimeter(&s->loops[i]);
        if (per > 0 && 2 * a / per < thick)
            mg_loop_free(&s->loops[i]);
        else
            s->loops[keep++] = s->loops[i];
    }
    s->n = keep;
}

/* "name":{"walls":[per slab],"caps":[per boundary: XOR of the slabs either side]} */
static mg_status put_region_kind(view_ctx *c, const mg_shape *r, const char *name, mg_buf *b, mg_error *err)
{
    static const mg_shape none = {0};
    size_t ns = c->slabs.n;
    mg_status st = MG_OK;
    mg_buf_printf(b, ",\"%s\":{\"walls\":[", name);
    for (size_t s = 0; s < ns && !st; s++) {
        mg_frame f = vw_axis_frame(c->slabs.axis, 0.5 * (c->slabs.z[s] + c->slabs.z[s + 1]));
        mg_buf_append(b, ",", s ? 1 : 0);
        st = put_shape(c, &r[s], &f, b, err);
    }
    mg_buf_append(b, "],\"caps\":[", 10);
    for (size_t s = 0; s <= ns && !st; s++) {
        mg_frame f = vw_axis_frame(c->slabs.axis, c->slabs.z[s]);
        mg_shape cap = {0};
        st = vw_bool(s ? &r[s - 1] : &none, s < ns ? &r[s] : &none, MG_BOOL_XOR, &cap, err);
        mg_buf_append(b, ",", s ? 1 : 0);
        if (!st)
            st = put_shape(c, &cap, &f, b, err);
        mg_shape_free(&cap);
    }
    mg_buf_append(b, "]}", 2);
    return st;
}

/* Overlap and gap regions per slab of one method, and their caps. */
static mg_status put_regions(view_ctx *c, vw_joint *mj, mg_buf *b, mg_error *err)
{
    size_t ns = c->slabs.n;
    mg_shape *ov = calloc(ns + 1, sizeof *ov), *gap = calloc(ns + 1, sizeof *gap);
    mg_status st = ov && gap ? MG_OK : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (viewer)");
    for (size_t s = 0; s < ns && !st; s++) {
        st = vw_slab_regions(mj, &c->slabs, s, &c->design_union[s], &ov[s], &gap[s], err);
        drop_slivers(&ov[s], VW_SLIVER);
        drop_slivers(&gap[s], VW_SLIVER);
    }
    mg_buf_printf(b, ",\"regions\":{\"axis\":%d,\"z\":", c->slabs.axis);
    put_nums(b, c->slabs.z, ns + 1);
    if (!st)
        st = put_region_kind(c, ov, "overlap", b, err);
    if (!st)
        st = put_region_kind(c, gap, "gap", b, err);
    mg_buf_append(b, "}", 1);
    for (size_t s = 0; s <= ns; s++) {
        if (ov)
            mg_shape_free(&ov[s]);
        if (gap)
            mg_shape_free(&gap[s]);
    }
    free(ov);
    free(gap);
    return st;
}

static mg_status put_method(view_ctx *c, const mg_view_method *m, mg_buf *b, mg_error *err)
{
    const mg_joint *model = m->model ? m->model : c->design;
    if (model->nparts != c->design->nparts)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "method '%s' has %zu part(s), the design %zu", m->name,
                       model->nparts, c->design->nparts);
    vw_joint *mj = NULL;
    mg_status st = m->model ? vw_joint_build(model, c->radius, false, &mj, err) : MG_OK;
    vw_joint *use = m->model ? mj : c->dj;
    mg_buf_append(b, "{\"name\":", 8);
    vw_json_str(b, m->name);
    mg_buf_append(b, ",", 1);
    if (!st)
        st = put_metrics(c, model, use, b, err);
    if (!st)
        st = put_meshes(c, use, b, err);
    if (!st)
        st = put_regions(c, use, b, err);
    if (!st)
        st = put_sections(c, use, b, err);
    mg_buf_append(b, "}", 1);
    vw_joint_free(mj);
    return st;
}

/* The box of every stock (assembled). */
static vw_qbox stock_box(const mg_joint *j)
{
    vw_qbox q = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
    for (size_t i = 0; i < j->nparts; i++) {
        mg_vec3 lo, hi;
        mg_stock_bbox(&j->parts[i].stock, &lo, &hi);
        q.lo = mg_v3_min(q.lo, lo);
        q.hi = mg_v3_max(q.hi, hi);
    }
    return q;
}

static mg_status put_data(view_ctx *c, const mg_view_method *methods, size_t n, mg_buf *b, mg_error *err)
{
    const mg_joint *j = c->design;
    mg_buf_append(b, "{\"format\":\"migumi-view 1\",\"title\":", 34);
    vw_json_str(b, c->o->title ? c->o->title : (j->meta.name ? j->meta.name : "joint"));
    put_field(b, ",\"radius\":", c->radius);
    put_field(b, ",\"state\":", c->o->key);
    mg_buf_append(b, ",\"box\":{\"lo\":", 13);
    put_vec(b, c->q.lo);
    mg_buf_append(b, ",\"hi\":", 6);
    put_vec(b, c->q.hi);
    mg_buf_append(b, "},", 2);
    mg_status st = put_joint(c, b, err);
    mg_buf_append(b, ",\"methods\":[", 12);
    for (size_t k = 0; k < n && !st; k++) {
        if (k)
            mg_buf_append(b, ",", 1);
        st = put_method(c, &methods[k], b, err);
    }
    mg_buf_append(b, "]}", 2);
    return st;
}

/* The template with @MG_CSS@, @MG_JS@ and @MG_DATA@ replaced. */
static mg_status put_page(const mg_buf *data, mg_buf *out, mg_error *err)
{
    const char *html = mg_view_asset("viewer.html");
    const char *css = mg_view_asset("viewer.css"), *js = mg_view_asset("viewer.js");
    if (!html || !css || !js)
        return mg_fail(err, MG_ERR_INTERNAL, NULL, 0, 0, "the viewer's page sources are not compiled in");
    static const char *const marks[3] = {"@MG_CSS@", "@MG_JS@", "@MG_DATA@"};
    const char *fill[3] = {css, js, data->data};
    size_t flen[3] = {strlen(css), strlen(js), data->len};
    const char *p = html;
    for (;;) {
        const char *best = NULL;
        int which = -1;
        for (int k = 0; k < 3; k++) {
            const char *q = strstr(p, marks[k]);
            if (q && (!best || q < best)) {
                best = q;
                which = k;
            }
        }
        if (!best) {
            mg_buf_append(out, p, strlen(p));
            break;
        }
        mg_buf_append(out, p, (size_t)(best - p));
        mg_buf_append(out, fill[which], flen[which]);
        p = best + strlen(marks[which]);
    }
    return out->failed ? mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (viewer page)") : MG_OK;
}

mg_status mg_view_html(const mg_joint *design, const mg_view_method *methods, size_t nmethods,
                       const mg_view_opts *o, mg_buf *out, mg_error *err)
{
    mg_view_opts def = mg_view_opts_default();
    if (!o)
        o = &def;
    if (nmethods == 0 || nmethods > MG_VIEW_MAX_METHODS)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "the viewer shows 1 to %d methods, %zu given",
                       MG_VIEW_MAX_METHODS, nmethods);
    if (design->nparts == 0)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "the joint has no part to show");
    view_ctx c = {.design = design, .o = o};
    c.radius = isnan(o->radius) ? design->tool_radius : o->radius;
    mg_status st = vw_check_radius(c.radius, err);
    if (st)
        return st;
    c.tol = o->flatten > 0 ? o->flatten : 0.05;
    c.stock = stock_box(design);
    double m = 2 * c.radius + 1; /* the quantisation box holds the mill paths too */
    c.q = (vw_qbox){mg_v3_sub(c.stock.lo, mg_v3(m, m, m)), mg_v3_add(c.stock.hi, mg_v3(m, m, m))};
    st = vw_joint_build(design, 0.0, true, &c.dj, err);
    if (!st)
        st = vw_slabs_plan(design, methods, nmethods, o->slabs > 0 ? o->slabs : 40, &c.slabs, err);
    if (!st)
        st = vw_design_unions(c.dj, &c.slabs, &c.design_union, err);
    mg_buf data = {0};
    if (!st)
        st = put_data(&c, methods, nmethods, &data, err);
    if (!st && data.failed)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (viewer data)");
    if (!st)
        st = put_page(&data, out, err);
    mg_buf_free(&data);
    if (c.design_union)
        for (size_t s = 0; s < c.slabs.n; s++)
            mg_shape_free(&c.design_union[s]);
    free(c.design_union);
    vw_slabs_free(&c.slabs);
    vw_joint_free(c.dj);
    return st;
}

mg_status mg_view_save(const mg_joint *design, const mg_view_method *methods, size_t nmethods,
                       const mg_view_opts *o, const char *path, mg_error *err)
{
    mg_buf b = {0};
    mg_status st = mg_view_html(design, methods, nmethods, o, &b, err);
    if (!st)
        st = mg_write_file_atomic(path, b.data, b.len, err);
    mg_buf_free(&b);
    return st;
}
