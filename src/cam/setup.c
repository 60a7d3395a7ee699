/* cam setups: a part's cuts grouped by tool direction, the machine frame and work zero
 * of each group, the milling order, and the toolpaths of every cut (docs/cam.md). */
#include "migumi/cam.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DIR_TOL 1e-9        /* 1 - cos of the angle under which two tool directions are one */
#define UPRIGHT_HEIGHT 100  /* mm: a typical clamping height under a hobby router's gantry */

static const char *axis_name(mg_vec3 d, char *buf, size_t cap)
{
    static const char *names[3][2] = {{"+X", "-X"}, {"+Y", "-Y"}, {"+Z", "-Z"}};
    for (int k = 0; k < 3; k++) {
        double c = mg_v3_get(d, k);
        if (fabs(fabs(c) - 1) < 1e-9)
            return names[k][c > 0 ? 0 : 1];
    }
    snprintf(buf, cap, "(%.4f, %.4f, %.4f)", d.x, d.y, d.z);
    return buf;
}

/* The box axis closest to d and its sign. */
static int main_axis(mg_vec3 d, int *sign)
{
    int a = 0;
    for (int k = 1; k < 3; k++)
        if (fabs(mg_v3_get(d, k)) > fabs(mg_v3_get(d, a)))
            a = k;
    *sign = mg_v3_get(d, a) >= 0 ? 1 : -1;
    return a;
}

static void dir_stem(mg_vec3 n, char *buf, size_t cap)
{
    int s, a = main_axis(n, &s);
    if (fabs(fabs(mg_v3_get(n, a)) - 1) < 1e-9)
        snprintf(buf, cap, "%c%c", s > 0 ? '+' : '-', "xyz"[a]);
    else
        snprintf(buf, cap, "n%.3f_%.3f_%.3f", n.x + 0.0, n.y + 0.0, n.z + 0.0);
}

/* Shape s mapped by p -> A p + t (A a rotation: arcs kept). */
static mg_status map_shape(const mg_shape *s, const double A[2][2], mg_vec2 t, mg_shape *out, mg_error *err)
{
    return mg_shape_affine(s, A, t, 0, out, err);
}

static void free_setup(mg_cam_setup *s)
{
    for (size_t i = 0; i < s->ncuts; i++) {
        mg_shape_free(&s->cuts[i].removed);
        mg_shape_free(&s->cuts[i].centres);
    }
    free(s->cuts);
    mg_shape_free(&s->stock);
    mg_cam_path_free(&s->path);
}

void mg_cam_job_free(mg_cam_job *j)
{
    for (size_t i = 0; i < j->nsetups; i++)
        free_setup(&j->setups[i]);
    free(j->setups);
    mg_warnings_free(&j->warnings);
    *j = (mg_cam_job){0};
}

/* The machine axes for tool direction n: machine X along the part axis of the longest
 * stock side across n (projected into the plane when n is oblique), Y = n x X. */
static mg_frame bed_frame(const mg_eval_part *p, mg_vec3 n)
{
    mg_vec3 ext = mg_v3_sub(p->hi, p->lo);
    int sign, a = main_axis(n, &sign);
    int b = (a + 1) % 3, c = (a + 2) % 3;
    int k = mg_v3_get(ext, c) > mg_v3_get(ext, b) + 1e-9 ? c : b;
    mg_vec3 u = {0, 0, 0};
    mg_v3_set(&u, k, 1);
    u = mg_v3_sub(u, mg_v3_scale(n, mg_v3_dot(u, n)));
    u = mg_v3_scale(u, 1 / mg_v3_len(u));
    return (mg_frame){{0, 0, 0}, u, mg_v3_cross(n, u), n};
}

/* Machine frame, stock projection and zero of a setup with tool direction n. */
static mg_status frame_setup(const mg_eval_part *p, mg_vec3 n, mg_cam_setup *s, mg_error *err)
{
    mg_frame f0 = bed_frame(p, n);
    mg_status st = MG_OK;
    double ztop, zbot;
    mg_shape proj = {0};
    if (st == MG_OK)
        st = mg_eval_stock_projection(p, &f0, &proj, &ztop, &zbot, err);
    if (st != MG_OK)
        return st;
    mg_bbox2 b = mg_shape_bbox(&proj);
    s->frame = f0;
    s->frame.origin = mg_v3_add(mg_v3_add(mg_v3_scale(f0.u, b.minx), mg_v3_scale(f0.v, b.miny)), mg_v3_scale(n, ztop));
    double I[2][2] = {{1, 0}, {0, 1}};
    st = map_shape(&proj, I, (mg_vec2){-b.minx, -b.miny}, &s->stock, err);
    mg_shape_free(&proj);
    s->zbot = zbot - ztop;
    return st;
}

/* Words for the setup: face up or jig tilt, rotation on the bed, zero; warnings. */
static void describe(const mg_eval_part *p, mg_cam_setup *s, size_t nsetups_part, mg_warnings *w)
{
    mg_vec3 n = s->frame.n;
    char b1[64], b2[64], b3[64];
    int sign, a = main_axis(n, &sign);
    double c = fabs(mg_v3_get(n, a));
    const char *pname = p->src->name;
    mg_vec3 ext = mg_v3_sub(p->hi, p->lo);
    s->oblique = fabs(c - 1) > 1e-9;
    mg_vec3 face = {0, 0, 0};
    mg_v3_set(&face, a, sign);
    if (!s->oblique) {
        snprintf(s->orientation, sizeof s->orientation,
                 "the part's %s face up (toward the spindle); machine +X along the part's %s, +Y along its %s",
                 axis_name(n, b1, sizeof b1), axis_name(s->frame.u, b2, sizeof b2), axis_name(s->frame.v, b3, sizeof b3));
    } else {
        mg_vec3 ax = mg_v3_cross(face, n);
        double l = mg_v3_len(ax);
        ax = mg_v3_scale(ax, 1 / l);
        double deg = acos(fmin(1, c)) * 180 / MG_PI;
        snprintf(s->orientation, sizeof s->orientation,
                 "oblique: the part's %s face up, tilted %.2f deg about the part's axis (%.4f, %.4f, %.4f) on a jig so "
                 "that the tool direction (%.4f, %.4f, %.4f) is vertical; machine +X along the part's %s",
                 axis_name(face, b1, sizeof b1), deg, ax.x, ax.y, ax.z, n.x, n.y, n.z,
                 axis_name(s->frame.u, b2, sizeof b2));
        mg_warn(w, "part %s setup %d: oblique tool direction (%.4f, %.4f, %.4f): needs a jig tilted %.2f deg", pname,
                s->number, n.x, n.y, n.z, deg);
    }
    snprintf(s->zero, sizeof s->zero,
             "Z0 on the stock's top face (highest point along the tool direction); X0 Y0 on the corner of the stock's "
             "rectangle with the smallest machine X and Y%s",
             s->oblique ? " (a corner of the bounding rectangle, not a stock vertex)" : "");
    /* The long axis of the stock is taken as the grain. */
    int la = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    double height = fabs(s->zbot);
    s->upright = a == la && mg_v3_get(ext, la) > 1.5 * fmin(mg_v3_get(ext, (la + 1) % 3), mg_v3_get(ext, (la + 2) % 3));
    if (s->upright)
        mg_warn(w, "part %s setup %d: end-grain / upright setup: the part stands %.1f mm tall along the spindle%s", pname,
                s->number, height,
                height > UPRIGHT_HEIGHT ? " (more than a typical 100 mm clamping height: check the Z travel)" : "");
    (void)nsetups_part;
}

/* Milling order: greedily a setup whose bottom face (-n) no earlier setup has milled. */
static void order_setups(mg_cam_setup *s, size_t n, mg_warnings *w, const char *pname)
{
    bool *done = calloc(n ? n : 1, sizeof *done);
    mg_cam_setup *out = malloc((n ? n : 1) * sizeof *out);
    if (!done || !out) {
        free(done);
        free(out);
        return; /* keep the grouping order */
    }
    /* milled faces: 6 flags (axis * 2 + (sign < 0)) */
    bool milled[6] = {false};
    for (size_t k = 0; k < n; k++) {
        long best = -1;
        int best_harm = 1 << 30;
        for (size_t i = 0; i < n; i++) {
            if (done[i])
                continue;
            int sg, a = main_axis(s[i].frame.n, &sg);
            int bottom = a * 2 + (sg > 0 ? 1 : 0), top = a * 2 + (sg > 0 ? 0 : 1);
            bool through = false;
            for (size_t c = 0; c < s[i].ncuts; c++)
                through |= s[i].cuts[c].through;
            int harm = milled[bottom] ? 1000 : 0;
            for (size_t j = 0; j < n; j++) { /* faces others would sit on that this one mills */
                if (j == i || done[j])
                    continue;
                int sj, aj = main_axis(s[j].frame.n, &sj);
                int bj = aj * 2 + (sj > 0 ? 1 : 0);
                harm += (bj == top) + (through && bj == bottom);
            }
            if (harm < best_harm) {
                best_harm = harm;
                best = (long)i;
            }
        }
        size_t i = (size_t)best;
        done[i] = true;
        int sg, a = main_axis(s[i].frame.n, &sg);
        s[i].on_milled_face = best_harm >= 1000;
        s[i].number = (int)k + 1;
        if (s[i].on_milled_face)
            mg_warn(w, "part %s setup %d: no unmilled face left to sit on; shim or support the part", pname, (int)k + 1);
        milled[a * 2 + (sg > 0 ? 0 : 1)] = true;
        for (size_t c = 0; c < s[i].ncuts; c++)
            if (s[i].cuts[c].through)
                milled[a * 2 + (sg > 0 ? 1 : 0)] = true;
        out[k] = s[i];
    }
    memcpy(s, out, n * sizeof *s);
    free(out);
    free(done);
}

typedef struct range_ctx {
    const mg_eval_part *p;
    const mg_frame *mf;
    double top, bot;
    mg_ivals iv, tmp;
    mg_status st;
} range_ctx;

static void range_at(range_ctx *c, double x, double y)
{
    mg_vec3 q = mg_v3_add(c->mf->origin, mg_v3_add(mg_v3_scale(c->mf->u, x), mg_v3_scale(c->mf->v, y)));
    if (c->st == MG_OK)
        c->st = mg_prism_line(&c->p->stock, q, c->mf->n, &c->iv, NULL);
    if (c->st == MG_OK && c->iv.n > 0) {
        c->top = fmax(c->top, c->iv.t[2 * c->iv.n - 1]);
        c->bot = fmin(c->bot, c->iv.t[0]);
    }
}

/* The stock's top and bottom (machine z) over region R: exact for a face-up box
 * (0 and zbot); over a tilted box sampled on R's boundary and a grid inside it, widened
 * by the sampling step times the largest slope of the box faces; other stocks: the
 * whole extent. */
static mg_status material_range(const mg_eval_part *p, const mg_cam_setup *s, const mg_shape *R, double *top,
                                double *bot, mg_error *err)
{
    *top = 0;
    *bot = s->zbot;
    int sg, a = main_axis(s->frame.n, &sg);
    double cz = fabs(mg_v3_get(s->frame.n, a));
    if (p->src->stock.kind != MG_STOCK_BOX || fabs(cz - 1) < 1e-9 || R->n == 0)
        return MG_OK;
    mg_bbox2 b = mg_shape_bbox(R);
    double h = fmax(0.5, fmax(b.maxx - b.minx, b.maxy - b.miny) / 64);
    range_ctx c = {.p = p, .mf = &s->frame, .top = -INFINITY, .bot = INFINITY};
    for (size_t l = 0; l < R->n; l++)
        for (size_t k = 0; k < R->loops[l].n; k++) {
            mg_vertex v0 = R->loops[l].v[k], v1 = R->loops[l].v[(k + 1) % R->loops[l].n];
            mg_arc arc;
            bool is_arc = mg_seg_arc(v0, v1, &arc);
            double len = is_arc ? arc.r * fabs(arc.sweep) : hypot(v1.x - v0.x, v1.y - v0.y);
            int m = (int)ceil(len / h);
            for (int i = 0; i < m; i++) {
                double t = (double)i / m;
                if (is_arc)
                    range_at(&c, arc.c.x + arc.r * cos(arc.a0 + t * arc.sweep), arc.c.y + arc.r * sin(arc.a0 + t * arc.sweep));
                else
                    range_at(&c, v0.x + t * (v1.x - v0.x), v0.y + t * (v1.y - v0.y));
            }
        }
    for (double x = b.minx + h / 2; x < b.maxx; x += h)
        for (double y = b.miny + h / 2; y < b.maxy; y += h)
            if (mg_shape_contains(R, (mg_vec2){x, y}))
                range_at(&c, x, y);
    mg_ivals_free(&c.iv);
    mg_ivals_free(&c.tmp);
    if (c.st != MG_OK)
        return mg_fail(err, c.st, NULL, 0, 0, "stock extent over a cut could not be computed");
    double margin = h * sqrt(1 - cz * cz) / cz;
    if (c.top > c.bot) {
        *top = fmin(0, c.top + margin);
        *bot = fmax(s->zbot, c.bot - margin);
    }
    return MG_OK;
}

/* One cut of setup s: its removed region, zero-relative depths, centre region, toolpath. */
static mg_status plan_cut(const mg_eval *e, const mg_eval_part *p, size_t k, const mg_cam_opts *o, mg_cam_setup *s,
                          mg_warnings *w, mg_error *err)
{
    const mg_prism *pr = &p->cuts[k];
    const mg_frame *cf = &pr->frame, *mf = &s->frame;
    mg_vec3 d = mg_v3_sub(cf->origin, mf->origin);
    double A[2][2] = {{mg_v3_dot(cf->u, mf->u), mg_v3_dot(cf->v, mf->u)},
                      {mg_v3_dot(cf->u, mf->v), mg_v3_dot(cf->v, mf->v)}};
    mg_cam_cut c = {.cut = k, .name = p->src->cuts[k].name, .radius = p->radius[k], .ztop = 0};
    c.zfloor = pr->zlo + mg_v3_dot(d, mf->n);
    const char *pname = p->src->name;
    double r = o->tool.diameter / 2;
    if (r > c.radius + 1e-9 && e->mode != MG_CUTS_DESIGN)
        mg_warn(w, "part %s cut %s: made for a bit of radius %.4g mm, milled with %.4g mm: corners stay uncut", pname,
                c.name, c.radius, r);
    mg_shape reach = {0};
    double bot;
    mg_status st = map_shape(&pr->shape, A, (mg_vec2){mg_v3_dot(d, mf->u), mg_v3_dot(d, mf->v)}, &c.removed, err);
    if (st == MG_OK)
        st = mg_cam_centre_region(&c.removed, &s->stock, r, &c.centres, err);
    if (st == MG_OK)
        st = mg_shape_dilate(&c.centres, r, &reach, err);
    if (st == MG_OK)
        st = material_range(p, s, &reach, &c.ztop, &bot, err);
    mg_shape_free(&reach);
    if (st == MG_OK && c.zfloor >= c.ztop - 1e-9) {
        mg_warn(w, "part %s cut %s: its floor is at or above the stock top: nothing to mill", pname, c.name);
        mg_shape_free(&c.removed);
        mg_shape_free(&c.centres);
        return MG_OK;
    }
    if (st == MG_OK && c.zfloor <= bot + 1e-9) {
        c.through = true;
        c.zfloor = fmax(c.zfloor, bot - o->through_allowance);
    }
    double depth = c.ztop - c.zfloor;
    bool flute = depth > o->tool.flute_length + 1e-9;
    if (st == MG_OK && (flute || depth > o->tool.stickout + 1e-9))
        st = mg_fail(err, MG_ERR_INPUT, NULL, p->src->cuts[k].line, p->src->cuts[k].col,
                     "part %s cut %s: %.3f mm deep below the stock top%s, more than the %s of %.3f mm of tool %s "
                     "(a longer tool: --tool upcut-1/4-long or --tool flute_length=L,stickout=S)",
                     pname, c.name, depth, c.through ? " (a through-cut)" : "", flute ? "flute length" : "stick-out",
                     flute ? o->tool.flute_length : o->tool.stickout, o->tool.name);
    if (st == MG_OK && c.centres.n == 0) {
        /* Nothing for the bit: say whether the cut misses the stock or is too narrow. */
        mg_shape mat = {0};
        st = mg_shape_boolean(&c.removed, &s->stock, MG_BOOL_INTERSECTION, &mat, err);
        if (st == MG_OK && mat.n == 0)
            mg_warn(w, "part %s cut %s: removes no material from the stock", pname, c.name);
        else if (st == MG_OK)
            mg_warn(w, "part %s cut %s: no place for the bit: the region is narrower than %.4g mm, left uncut", pname,
                    c.name, 2 * r);
        mg_shape_free(&mat);
        mg_shape_free(&c.removed);
        return st;
    }
    if (st != MG_OK) {
        mg_shape_free(&c.removed);
        mg_shape_free(&c.centres);
        return st;
    }
    s->cuts[s->ncuts++] = c; /* its toolpath follows once the setup's cuts are ordered */
    return MG_OK;
}

static int cmp_floor(const void *a, const void *b)
{
    double x = ((const mg_cam_cut *)a)->zfloor, y = ((const mg_cam_cut *)b)->zfloor;
    return x > y ? -1 : x < y ? 1 : 0;
}

/* Every setup of one part, appended to out. */
static mg_status plan_part(const mg_eval *e, const mg_eval_part *p, const mg_cam_opts *o, mg_cam_job *out,
                           mg_error *err)
{
    size_t n = p->ncuts, ng = 0;
    size_t *group = malloc((n ? n : 1) * sizeof *group);
    mg_vec3 *dirs = malloc((n ? n : 1) * sizeof *dirs);
    mg_cam_setup *s = calloc(n ? n : 1, sizeof *s);
    mg_status st = group && dirs && s ? MG_OK : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t k = 0; st == MG_OK && k < n; k++) {
        mg_vec3 cn = p->cuts[k].frame.n;
        size_t g = 0;
        while (g < ng && mg_v3_dot(dirs[g], cn) < 1 - DIR_TOL)
            g++;
        if (g == ng)
            dirs[ng++] = cn;
        group[k] = g;
    }
    for (size_t g = 0; st == MG_OK && g < ng; g++) {
        s[g].part = p->index;
        dir_stem(dirs[g], s[g].direction, sizeof s[g].direction);
        st = frame_setup(p, dirs[g], &s[g], err);
        if (st == MG_OK && !(s[g].cuts = calloc(n, sizeof *s[g].cuts)))
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    /* Numbers for messages before ordering: grouping order. */
    for (size_t g = 0; g < ng; g++)
        s[g].number = (int)g + 1;
    for (size_t k = 0; st == MG_OK && k < n; k++)
        if (p->cuts[k].shape.n > 0)
            st = plan_cut(e, p, k, o, &s[group[k]], &out->warnings, err);
        else
            mg_warn(&out->warnings, "part %s cut %s: removes nothing", p->src->name, p->src->cuts[k].name);
    /* Shallow cuts first. */
    for (size_t g = 0; st == MG_OK && g < ng; g++) {
        qsort(s[g].cuts, s[g].ncuts, sizeof *s[g].cuts, cmp_floor);
        for (size_t c = 0; st == MG_OK && c < s[g].ncuts; c++) {
            mg_cam_cut *cc = &s[g].cuts[c];
            st = mg_cam_pocket(&cc->centres, cc->ztop, cc->zfloor, o, &s[g].path, &cc->stats, err);
            s[g].time_s += cc->stats.time_s;
        }
    }
    /* Drop setups with nothing to mill. */
    size_t m = 0;
    for (size_t g = 0; g < ng; g++) {
        if (st == MG_OK && s[g].ncuts > 0)
            s[m++] = s[g];
        else
            free_setup(&s[g]);
    }
    if (st == MG_OK) {
        order_setups(s, m, &out->warnings, p->src->name);
        for (size_t g = 0; g < m; g++)
            describe(p, &s[g], m, &out->warnings);
        mg_cam_setup *ns = realloc(out->setups, (out->nsetups + m + 1) * sizeof *ns);
        if (!ns) {
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        } else {
            out->setups = ns;
            memcpy(out->setups + out->nsetups, s, m * sizeof *s);
            out->nsetups += m;
            m = 0;
        }
    }
    for (size_t g = 0; g < m; g++)
        free_setup(&s[g]);
    free(s);
    free(group);
    free(dirs);
    return st;
}

mg_status mg_cam_build(const mg_eval *e, const mg_cam_opts *o, mg_cam_progress progress, void *ctx, mg_cam_job *out,
                       mg_error *err)
{
    *out = (mg_cam_job){.eval = e, .opts = *o};
    mg_status st = mg_cam_tool_check(&o->tool, err);
    if (st == MG_OK && (!(o->safe_height > 0) || !(o->clearance >= 0) || !(o->through_allowance >= 0) ||
                        !(o->ramp_angle > 0 && o->ramp_angle <= 90) || o->max_ramp_laps < 1 || !(o->rapid_rate > 0)))
        st = mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "cam options out of range");
    if (st == MG_OK && o->part >= (long)e->nparts)
        st = mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "no part %ld", o->part);
    for (size_t i = 0; st == MG_OK && i < e->nparts; i++) {
        if (o->part >= 0 && (size_t)o->part != i)
            continue;
        st = plan_part(e, &e->parts[i], o, out, err);
        if (progress)
            progress(ctx, i + 1, e->nparts);
    }
    if (st != MG_OK)
        mg_cam_job_free(out);
    return st;
}
