/* MiGumi JSON import, stage 3: LinkedHeightField3D extrusions to stock and cuts, parts
 * recognised as Difference(stock LHF, cut LHFs). */
#include "json_import.h"
#include "json_extras.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- 3D: LHF extrusions, parts ---- */

static double dot3(mg_vec3 a, mg_vec3 b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

static mg_vec3 cross3(mg_vec3 a, mg_vec3 b)
{
    return (mg_vec3){a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

mg_vec3 ji_rot_apply(const double R[3][3], mg_vec3 p)
{
    return (mg_vec3){R[0][0] * p.x + R[0][1] * p.y + R[0][2] * p.z,
                     R[1][0] * p.x + R[1][1] * p.y + R[1][2] * p.z,
                     R[2][0] * p.x + R[2][1] * p.y + R[2][2] * p.z};
}

/* Rx(ax) Ry(ay) Rz(az): how EulerRotate3D transforms a shape in the GLSL renderer. */
mg_xform ji_euler_shape(double ax, double ay, double az)
{
    double ca = cos(ax), sa = sin(ax), cb = cos(ay), sb = sin(ay), cc = cos(az), sc = sin(az);
    mg_xform x = mg_xform_identity();
    x.rot[0][0] = cb * cc;
    x.rot[0][1] = -cb * sc;
    x.rot[0][2] = sb;
    x.rot[1][0] = ca * sc + sa * sb * cc;
    x.rot[1][1] = ca * cc - sa * sb * sc;
    x.rot[1][2] = -sa * cb;
    x.rot[2][0] = sa * sc - ca * sb * cc;
    x.rot[2][1] = sa * cc + ca * sb * sc;
    x.rot[2][2] = ca * cb;
    return x;
}

/* One LinkedHeightField3D after the geometry transforms above it are baked in. */
typedef struct rawlhf {
    size_t node;
    mg_frame f; /* origin o, unit normal n, (u, v) derived from n */
    double h;   /* mm, > 0 */
    mg_csg *prof;
} rawlhf;

typedef struct pbuild {
    bool has_stock;
    rawlhf stock;
    rawlhf *cuts;
    size_t ncuts, cap;
} pbuild;

static void pbuild_free(pbuild *b)
{
    if (b->has_stock)
        mg_csg_free(b->stock.prof);
    for (size_t k = 0; k < b->ncuts; k++)
        mg_csg_free(b->cuts[k].prof);
    free(b->cuts);
    memset(b, 0, sizeof *b);
}

/* Place a sketch given on plane (o, n) in part coordinates, then move it by T. */
static mg_status place_lhf(jctx *c, size_t i, mg_vec3 o, mg_vec3 n, double h, mg_csg *prof,
                           const mg_xform *T, rawlhf *out)
{
    mg_error e;
    mg_error_clear(&e);
    mg_frame f0;
    if (mg_frame_from_normal(o, n, &f0, &e) != MG_OK) {
        mg_csg_free(prof);
        return NFAIL(c, i, MG_ERR_INPUT, "%s: plane: %s", c->nodes[i].type, e.msg);
    }
    mg_vec3 ow = mg_xform_apply(T, o), nw = ji_rot_apply(T->rot, f0.n);
    if (mg_frame_from_normal(ow, nw, &out->f, &e) != MG_OK) {
        mg_csg_free(prof);
        return NFAIL(c, i, MG_ERR_INPUT, "%s: plane: %s", c->nodes[i].type, e.msg);
    }
    /* The rotated sketch axis Ru0 against the u derived from the rotated normal. */
    mg_vec3 ru = ji_rot_apply(T->rot, f0.u);
    double th = atan2(dot3(cross3(out->f.u, ru), out->f.n), dot3(out->f.u, ru));
    if (prof && fabs(th) > 1e-15) {
        double A[2][2] = {{cos(th), -sin(th)}, {sin(th), cos(th)}};
        mg_status s = ji_xform2(c, i, prof, A, (mg_vec2){0, 0});
        if (s != MG_OK) {
            mg_csg_free(prof);
            return s;
        }
    }
    out->node = i;
    out->h = h;
    out->prof = prof;
    return MG_OK;
}

static mg_status eval_lhf(jctx *c, size_t i, const mg_xform *T, rawlhf *out)
{
    mg_status s;
    if (ji_is(c, i, "Box3D") || ji_is(c, i, "Cuboid3D")) {
        /* Half-extents (current geolipi); as an LHF on +Z: u = -Y, v = +X. */
        jval hs;
        if ((s = ji_get_num(c, i, "size", NULL, 3, &hs)) != MG_OK)
            return s;
        if (!(hs.v[0] > 0 && hs.v[1] > 0 && hs.v[2] > 0))
            return NFAIL(c, i, MG_ERR_INPUT, "%s: size must be positive", c->nodes[i].type);
        double hx = hs.v[0] * c->unit, hy = hs.v[1] * c->unit, hz = hs.v[2] * c->unit;
        mg_vertex v[4] = {{-hy, -hx, 0}, {hy, -hx, 0}, {hy, hx, 0}, {-hy, hx, 0}};
        mg_csg *prof = mg_csg_new_loop(v, 4);
        if (!prof)
            return ji_oom(c);
        return place_lhf(c, i, (mg_vec3){0, 0, -hz}, (mg_vec3){0, 0, 1}, 2 * hz, prof, T, out);
    }
    size_t ip, ia;
    if ((s = ji_get_input(c, i, "plane", NULL, &ip)) != MG_OK ||
        (s = ji_get_input(c, i, "apply_height", NULL, &ia)) != MG_OK)
        return s;
    if (!ji_is(c, ip, "PlaneV23D"))
        return ji_is_known(c->nodes[ip].type)
                   ? NFAIL(c, i, MG_ERR_INPUT, "LinkedHeightField3D: input 'plane' must be a "
                           "Plane3D/PlaneV23D node, not %s", c->nodes[ip].type)
                   : ji_bad_type(c, ip, "a plane");
    if (!ji_is(c, ia, "ApplyHeight"))
        return ji_is_known(c->nodes[ia].type)
                   ? NFAIL(c, i, MG_ERR_INPUT, "LinkedHeightField3D: input 'apply_height' must be "
                           "an ApplyHeight node, not %s", c->nodes[ia].type)
                   : ji_bad_type(c, ia, "an ApplyHeight");
    jval o, n;
    double h;
    if ((s = ji_enter(c, ip)) != MG_OK)
        return s;
    s = ji_get_num(c, ip, "origin", NULL, 3, &o);
    if (s == MG_OK)
        s = ji_get_num(c, ip, "normal", NULL, 3, &n);
    ji_leave(c, ip);
    if (s != MG_OK)
        return s;
    if ((s = ji_enter(c, ia)) != MG_OK)
        return s;
    s = ji_get_scalar(c, ia, "height", NULL, &h);
    if (s == MG_OK && !(h > 0))
        s = NFAIL(c, ia, MG_ERR_INPUT, "ApplyHeight: height must be > 0, got %g (a MiGumi extrusion "
                  "with height <= 0 is empty)", h);
    size_t ie = 0;
    if (s == MG_OK)
        s = ji_get_input(c, ia, "expr", NULL, &ie);
    mg_csg *prof = NULL;
    if (s == MG_OK)
        s = ji_eval2d(c, ie, &prof);
    ji_leave(c, ia);
    if (s != MG_OK)
        return s;
    double u = c->unit;
    return place_lhf(c, i, (mg_vec3){o.v[0] * u, o.v[1] * u, o.v[2] * u},
                     (mg_vec3){n.v[0], n.v[1], n.v[2]}, h * u, prof, T, out);
}

/* Geometry wrappers: pass-throughs and transforms. Returns true (and the child and the
 * composed transform) for a wrapper node. */
static mg_status unwrap3(jctx *c, size_t i, mg_xform *T, size_t *kid, bool *wrapped)
{
    *wrapped = false;
    mg_status s;
    if (ji_is(c, i, "SetMaterial") || ji_is(c, i, "MarkerNode")) {
        *wrapped = true;
        return ji_get_input(c, i, "expr", NULL, kid);
    }
    if (ji_is(c, i, "Translate3D") || ji_is(c, i, "EulerRotate3D")) {
        *wrapped = true;
        jval p;
        bool tr = ji_is(c, i, "Translate3D");
        if ((s = ji_get_num(c, i, tr ? "offset" : "angles", "param", 3, &p)) != MG_OK)
            return s;
        mg_xform a;
        if (tr) {
            a = mg_xform_identity();
            a.t = (mg_vec3){p.v[0] * c->unit, p.v[1] * c->unit, p.v[2] * c->unit};
        } else {
            a = ji_euler_shape(p.v[0], p.v[1], p.v[2]);
        }
        *T = mg_xform_compose(T, &a);
        return ji_get_input(c, i, "expr", NULL, kid);
    }
    return MG_OK;
}

/* a node eval_lhf reads: an extrusion or a box */
static bool is_extrusion(const jctx *c, size_t i)
{
    return ji_is(c, i, "LinkedHeightField3D") || ji_is(c, i, "Box3D") || ji_is(c, i, "Cuboid3D");
}

static mg_status walk_cuts(jctx *c, size_t i, mg_xform T, pbuild *b)
{
    mg_status s = ji_enter(c, i);
    if (s != MG_OK)
        return s;
    size_t kid;
    bool wrapped;
    s = unwrap3(c, i, &T, &kid, &wrapped);
    if (s == MG_OK && wrapped) {
        s = walk_cuts(c, kid, T, b);
    } else if (s == MG_OK && is_extrusion(c, i)) {
        if (b->ncuts == b->cap) {
            size_t nc = b->cap ? 2 * b->cap : 4;
            rawlhf *nn = realloc(b->cuts, nc * sizeof *nn);
            if (!nn) {
                ji_leave(c, i);
                return ji_oom(c);
            }
            b->cuts = nn;
            b->cap = nc;
        }
        s = eval_lhf(c, i, &T, &b->cuts[b->ncuts]);
        if (s == MG_OK)
            b->ncuts++;
    } else if (s == MG_OK && ji_is(c, i, "Union")) {
        size_t seen = 0;
        for (size_t k = 0; k < c->nodes[i].nin && s == MG_OK; k++) {
            const jconn *e = &c->conns[c->nodes[i].in[k]];
            if (strcmp(e->input, "expr") == 0) {
                seen++;
                s = walk_cuts(c, e->src, T, b);
            }
        }
        if (s == MG_OK && !seen)
            s = NFAIL(c, i, MG_ERR_INPUT, "Union: no inputs connected to 'expr'");
    } else if (s == MG_OK) {
        s = ji_bad_type(c, i, "a cut (expected LinkedHeightField3D extrusions, or a Union of them)");
    }
    ji_leave(c, i);
    return s;
}

static mg_status walk_solid(jctx *c, size_t i, mg_xform T, pbuild *b)
{
    mg_status s = ji_enter(c, i);
    if (s != MG_OK)
        return s;
    size_t kid;
    bool wrapped;
    s = unwrap3(c, i, &T, &kid, &wrapped);
    if (s == MG_OK && wrapped) {
        s = walk_solid(c, kid, T, b);
    } else if (s == MG_OK && is_extrusion(c, i)) {
        s = eval_lhf(c, i, &T, &b->stock);
        if (s == MG_OK)
            b->has_stock = true;
    } else if (s == MG_OK && ji_is(c, i, "Difference")) {
        size_t ia, ib;
        s = ji_get_input(c, i, "expr_0", "expr1", &ia);
        if (s == MG_OK)
            s = ji_get_input(c, i, "expr_1", "expr2", &ib);
        if (s == MG_OK)
            s = walk_solid(c, ia, T, b);
        if (s == MG_OK)
            s = walk_cuts(c, ib, T, b);
    } else if (s == MG_OK) {
        s = ji_bad_type(c, i, "a part solid (expected a LinkedHeightField3D stock, or Difference(stock, "
                           "cuts))");
    }
    ji_leave(c, i);
    return s;
}

static bool axis_aligned(mg_vec3 n)
{
    int zeros = (fabs(n.x) <= 1e-12) + (fabs(n.y) <= 1e-12) + (fabs(n.z) <= 1e-12);
    return zeros == 2;
}

/* An axis-aligned rectangle: 4 straight edges, every vertex a corner of the bbox, each
 * edge changing exactly one coordinate (within 1e-9 of the size, so that a rectangle
 * turned by a multiple of 90 degrees still counts). */
static bool is_rect(const mg_csg *p, double *x0, double *y0, double *x1, double *y1)
{
    if (!p || p->kind != MG_CSG_LOOP || p->loop.n != 4)
        return false;
    const mg_vertex *v = p->loop.v;
    double ax = v[0].x, bx = v[0].x, ay = v[0].y, by = v[0].y;
    for (int k = 0; k < 4; k++) {
        if (v[k].bulge != 0.0)
            return false;
        ax = fmin(ax, v[k].x);
        bx = fmax(bx, v[k].x);
        ay = fmin(ay, v[k].y);
        by = fmax(by, v[k].y);
    }
    if (!(ax < bx && ay < by))
        return false;
    double tol = 1e-9 * fmax(fmax(bx - ax, by - ay), fmax(fmax(fabs(ax), fabs(bx)), fmax(fabs(ay), fabs(by))));
#define NEAR(a, b) (fabs((a) - (b)) <= tol)
    for (int k = 0; k < 4; k++) {
        const mg_vertex *a = &v[k], *b = &v[(k + 1) % 4];
        if ((!NEAR(a->x, ax) && !NEAR(a->x, bx)) || (!NEAR(a->y, ay) && !NEAR(a->y, by)))
            return false;
        if (NEAR(a->x, b->x) == NEAR(a->y, b->y))
            return false;
    }
#undef NEAR
    *x0 = ax;
    *y0 = ay;
    *x1 = bx;
    *y1 = by;
    return true;
}

static bool is_circle(const mg_csg *p, double *cx, double *cy, double *r)
{
    if (!p || p->kind != MG_CSG_LOOP || p->loop.n != 2)
        return false;
    const mg_vertex *v = p->loop.v;
    if (fabs(v[0].bulge) != 1.0 || v[1].bulge != v[0].bulge)
        return false;
    *cx = 0.5 * (v[0].x + v[1].x);
    *cy = 0.5 * (v[0].y + v[1].y);
    *r = 0.5 * hypot(v[1].x - v[0].x, v[1].y - v[0].y);
    return *r > 0;
}

static mg_status make_stock(jctx *c, const char *part, rawlhf *r, mg_stock *s)
{
    memset(s, 0, sizeof *s);
    if (r->prof && r->prof->kind == MG_CSG_COMPLEMENT && r->prof->nkids == 1) {
        mg_warn(c->warn, "node %s: part '%s': dropped the Complement at the root of the stock "
                "sketch (it would make the solid unbounded; a polyset-conversion artefact)",
                c->nodes[r->node].id, part);
        mg_csg *k = r->prof->kids[0];
        r->prof->nkids = 0;
        mg_csg_free(r->prof);
        r->prof = k;
    }
    if (!r->prof)
        return NFAIL(c, r->node, MG_ERR_INPUT, "part '%s': the stock sketch is empty", part);
    double x0, y0, x1, y1, cx, cy, rad;
    if (axis_aligned(r->f.n) && is_rect(r->prof, &x0, &y0, &x1, &y1)) {
        s->kind = MG_STOCK_BOX;
        s->min = (mg_vec3){INFINITY, INFINITY, INFINITY};
        s->max = (mg_vec3){-INFINITY, -INFINITY, -INFINITY};
        for (int k = 0; k < 8; k++) {
            mg_vec3 p = mg_frame_to_world(&r->f, (k & 1) ? x1 : x0, (k & 2) ? y1 : y0, (k & 4) ? r->h : 0);
            s->min = (mg_vec3){fmin(s->min.x, p.x), fmin(s->min.y, p.y), fmin(s->min.z, p.z)};
            s->max = (mg_vec3){fmax(s->max.x, p.x), fmax(s->max.y, p.y), fmax(s->max.z, p.z)};
        }
        mg_csg_free(r->prof);
    } else if (is_circle(r->prof, &cx, &cy, &rad)) {
        s->kind = MG_STOCK_CYLINDER;
        s->base = mg_frame_to_world(&r->f, cx, cy, 0);
        s->axis = r->f.n;
        s->radius = rad;
        s->length = r->h;
        if (mg_frame_from_normal(s->base, s->axis, &s->frame, NULL) != MG_OK)
            s->frame = r->f;
        mg_csg_free(r->prof);
    } else {
        s->kind = MG_STOCK_EXTRUDE;
        s->frame = r->f;
        s->height = r->h;
        s->profile = r->prof;
    }
    r->prof = NULL;
    return MG_OK;
}

static void cut_extras(jctx *c, size_t node, const char **name, double *radius, double *depth)
{
    *name = NULL;
    *radius = NAN;
    *depth = NAN;
    json_t *e = json_object_get(c->extra_cuts, c->nodes[node].id);
    if (!json_is_object(e))
        return;
    json_t *n = json_object_get(e, "name"), *r = json_object_get(e, "radius_mm");
    json_t *d = json_object_get(e, "depth_mm");
    if (json_is_string(n))
        *name = json_string_value(n);
    if (json_is_number(r) && isfinite(json_number_value(r)) && json_number_value(r) >= 0)
        *radius = json_number_value(r);
    if (json_is_number(d) && isfinite(json_number_value(d)) && json_number_value(d) >= 0)
        *depth = json_number_value(d);
}

bool ji_ident_ok(const char *s)
{
    if (!s || !*s || (*s >= '0' && *s <= '9'))
        return false;
    for (; *s; s++)
        if (!((*s >= 'A' && *s <= 'Z') || (*s >= 'a' && *s <= 'z') || (*s >= '0' && *s <= '9') || *s == '_'))
            return false;
    return true;
}

static mg_status make_cut(jctx *c, const char *part, mg_part *P, rawlhf *r, size_t index, mg_cut *cut)
{
    memset(cut, 0, sizeof *cut);
    cut->radius = NAN;
    mg_vec3 n = r->f.n;
    double smin, smax;
    mg_jx_stock_extent(&P->stock, n, &smin, &smax);
    double po = dot3(r->f.origin, n), pe = po + r->h;
    double eps = 1e-7 + 1e-12 * (fabs(smin) + fabs(smax));
    cut->depth = r->h;
    cut->frame = r->f;
    if (!(pe >= smax - eps) && po <= smin + eps) {
        /* Case B: open toward -n' (the plane origin side). */
        cut->frame.n = (mg_vec3){-n.x, -n.y, -n.z};
        cut->frame.u = (mg_vec3){-r->f.u.x, -r->f.u.y, -r->f.u.z};
        double A[2][2] = {{-1, 0}, {0, 1}};
        mg_status s = ji_xform2(c, r->node, r->prof, A, (mg_vec2){0, 0});
        if (s != MG_OK)
            return s;
    } else {
        /* Case A: open toward +n' (the far end); case C warns. */
        cut->frame.origin = (mg_vec3){r->f.origin.x + r->h * n.x, r->f.origin.y + r->h * n.y,
                                      r->f.origin.z + r->h * n.z};
        if (!(pe >= smax - eps))
            mg_warn(c->warn, "node %s: part '%s': cut lies inside the stock at both ends (a blind "
                    "internal pocket no 3-axis bit reaches); imported as open toward +normal",
                    c->nodes[r->node].id, part);
    }
    const char *xname;
    double xdepth;
    cut_extras(c, r->node, &xname, &cut->radius, &xdepth);
    if (cut->frame.n.x == n.x && cut->frame.n.y == n.y && cut->frame.n.z == n.z && xdepth <= r->h) {
        /* Exported from a cut whose plane lies inside the stock: restore that plane (the
         * semi-infinite cut above it is the same solid inside the stock). */
        cut->depth = xdepth;
        cut->frame.origin = (mg_vec3){r->f.origin.x + xdepth * n.x, r->f.origin.y + xdepth * n.y,
                                      r->f.origin.z + xdepth * n.z};
    }
    char buf[64];
    const char *name = xname;
    bool dup = false;
    if (name)
        for (size_t k = 0; k < P->ncuts; k++)
            dup |= strcmp(P->cuts[k].name, name) == 0;
    if (!name || !ji_ident_ok(name) || dup) {
        snprintf(buf, sizeof buf, "cut%zu", index + 1);
        for (size_t tries = 0;; tries++) {
            bool taken = false;
            for (size_t k = 0; k < P->ncuts; k++)
                taken |= strcmp(P->cuts[k].name, buf) == 0;
            if (!taken)
                break;
            snprintf(buf, sizeof buf, "cut%zu_%zu", index + 1, tries + 2);
        }
        name = buf;
    }
    cut->name = mg_strdup(name);
    if (!cut->name)
        return ji_oom(c);
    cut->profile = r->prof;
    r->prof = NULL;
    return MG_OK;
}

/* ---- parts ---- */

char *ji_sanitize_name(const char *s)
{
    size_t n = strlen(s);
    char *d = malloc(n + 2);
    if (!d)
        return NULL;
    size_t o = 0;
    if (n == 0 || (s[0] >= '0' && s[0] <= '9'))
        d[o++] = '_';
    for (size_t k = 0; k < n; k++) {
        char ch = s[k];
        bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_';
        d[o++] = ok ? ch : '_';
    }
    d[o] = '\0';
    return d;
}


void ji_part_free(mg_part *p)
{
    free(p->name);
    mg_csg_free(p->stock.profile);
    for (size_t k = 0; k < p->ncuts; k++) {
        free(p->cuts[k].name);
        mg_csg_free(p->cuts[k].profile);
    }
    free(p->cuts);
    memset(p, 0, sizeof *p);
}

mg_status ji_build_part(jctx *c, size_t i, const char *name, mg_part *P)
{
    memset(P, 0, sizeof *P);
    size_t e;
    mg_status s = ji_get_input(c, i, "expr", NULL, &e);
    if (s != MG_OK)
        return s;
    pbuild b;
    memset(&b, 0, sizeof b);
    s = ji_enter(c, i);
    if (s != MG_OK)
        return s;
    s = walk_solid(c, e, mg_xform_identity(), &b);
    ji_leave(c, i);
    if (s != MG_OK) {
        pbuild_free(&b);
        return s;
    }
    s = make_stock(c, name, &b.stock, &P->stock);
    if (s != MG_OK) {
        pbuild_free(&b);
        return s;
    }
    P->cuts = calloc(b.ncuts ? b.ncuts : 1, sizeof *P->cuts);
    if (!P->cuts) {
        pbuild_free(&b);
        ji_part_free(P);
        return ji_oom(c);
    }
    for (size_t k = 0; k < b.ncuts; k++) {
        if (!b.cuts[k].prof) {
            mg_warn(c->warn, "node %s: part '%s': cut sketch is empty; cut skipped",
                    c->nodes[b.cuts[k].node].id, name);
            continue;
        }
        s = make_cut(c, name, P, &b.cuts[k], P->ncuts, &P->cuts[P->ncuts]);
        if (s != MG_OK) {
            pbuild_free(&b);
            ji_part_free(P);
            return s;
        }
        P->ncuts++;
    }
    pbuild_free(&b);
    return MG_OK;
}
